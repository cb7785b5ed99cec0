"""The tutorials in notebooks/ run top to bottom.

Each notebook is executed by nbclient in a subprocess with a fresh kernel, the way
Drake's ``jupyter_bazel`` tests its own: ``_DRAKE_DEPRECATION_IS_ERROR=1`` (read by
pydrake, C++ and Python alike) plus an injected first cell make every
``DrakeDeprecationWarning`` an error, and ``DRAKE_SNAKE_TEST`` tells the notebook's
``running_as_notebook`` switch to use short horizons and skip anything that blocks.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
#: The tutorials, in reading order; a missing one fails its test.
NOTEBOOKS = (
    "01_solve_a_pose",
    "02_roll_by_winding",
    "03_compose_a_diagram",
    "04_pipe_tracking",
    "05_insertion",
)
#: The one tutorial committed with its rendered outputs (run in full, as a person runs it),
#: so that the repository shows its figure; the others are committed without outputs.
RENDERED = "01_solve_a_pose"
#: Per-cell time limit (s) of the kernel; a notebook that hangs fails instead.
CELL_TIMEOUT = 600

#: The injected first cell. pydrake installs its own filter for the warning when
#: pydrake.common.deprecation is first imported, so import it before tightening.
PRELUDE = """\
import warnings
from pydrake.common.deprecation import DrakeDeprecationWarning
warnings.simplefilter("error", DrakeDeprecationWarning)
"""

#: Run in a subprocess: read the notebook, inject PRELUDE, execute, write the result.
RUNNER = """\
import sys
import nbformat
from nbclient import NotebookClient

source, executed, cwd, timeout, prelude = sys.argv[1:6]
nb = nbformat.read(source, as_version=4)
nb.cells.insert(0, nbformat.v4.new_code_cell(prelude))
client = NotebookClient(
    nb, timeout=int(timeout), kernel_name="python3", resources={"metadata": {"path": cwd}}
)
try:
    client.execute()
finally:
    nbformat.write(nb, executed)
"""


def execute_notebook(path, workdir):
    """Execute ``path`` in ``workdir`` under the test settings; returns (process, executed nb)."""
    env = dict(os.environ)
    env.update(DRAKE_SNAKE_TEST="1", _DRAKE_DEPRECATION_IS_ERROR="1")
    # the kernel's inline backend is what a reader gets; a test runner's Agg must not leak
    env.pop("MPLBACKEND", None)
    executed = Path(workdir) / f"{Path(path).stem}.executed.ipynb"
    proc = subprocess.run(
        [sys.executable, "-c", RUNNER, str(path), str(executed), str(workdir)]
        + [str(CELL_TIMEOUT), PRELUDE],
        cwd=workdir,
        env=env,
        capture_output=True,
        text=True,
        timeout=4 * CELL_TIMEOUT,
    )
    nb = json.loads(executed.read_text(encoding="utf-8")) if executed.is_file() else None
    return proc, nb


def _outputs(nb):
    return [out for cell in nb["cells"] if cell["cell_type"] == "code" for out in cell["outputs"]]


def _code(nb):
    return "\n".join("".join(cell["source"]) for cell in nb["cells"] if cell["cell_type"] == "code")


def _shape(nb):
    """Per code cell, what it shows: the kind of each output (and the data's types)."""
    return [
        [(o["output_type"], sorted(o.get("data", {}))) for o in cell["outputs"]]
        for cell in nb["cells"]
        if cell["cell_type"] == "code"
    ]


@pytest.mark.parametrize("name", [n for n in NOTEBOOKS if n != RENDERED])
def test_notebook_is_committed_without_outputs(name):
    path = NOTEBOOK_DIR / f"{name}.ipynb"
    nb = json.loads(path.read_text(encoding="utf-8"))
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [], f"{path.name}: a cell was committed with outputs"
            assert cell["execution_count"] is None
    # the switch that the test relies on to shorten the notebook
    assert "running_as_notebook = " in _code(nb)
    assert "DRAKE_SNAKE_TEST" in _code(nb)


def test_the_rendered_notebook_shows_its_figure_from_one_clean_run():
    nb = json.loads((NOTEBOOK_DIR / f"{RENDERED}.ipynb").read_text(encoding="utf-8"))
    code = [cell for cell in nb["cells"] if cell["cell_type"] == "code"]
    # run top to bottom once, in order, without errors
    assert [cell["execution_count"] for cell in code] == list(range(1, len(code) + 1))
    outputs = _outputs(nb)
    assert not [o for o in outputs if o["output_type"] == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert images and all(len(o["data"]["image/png"]) > 10_000 for o in images)
    assert "running_as_notebook = " in _code(nb) and "DRAKE_SNAKE_TEST" in _code(nb)
    # executed as a person runs it, not under the test switch (no cell execution metadata
    # from nbclient either: only what a reader sees)
    assert all("execution" not in cell.get("metadata", {}) for cell in code)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs_top_to_bottom(name, tmp_path):
    proc, nb = execute_notebook(NOTEBOOK_DIR / f"{name}.ipynb", tmp_path)
    assert proc.returncode == 0, f"{name} failed:\n{proc.stderr[-6000:]}"
    outputs = _outputs(nb)
    errors = [o for o in outputs if o["output_type"] == "error"]
    assert not errors, errors
    # every tutorial ends in something to look at: a plot, and the Meshcat it drew in
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert images, f"{name} showed no figure"
    text = "".join(
        "".join(o.get("text", "")) + "".join(o.get("data", {}).get("text/plain", ""))
        for o in outputs
    )
    assert "http://localhost:" in text, f"{name} printed no (localhost) Meshcat URL"
    # the last code cell shows something: a figure or a printed result
    last = [c for c in nb["cells"] if c["cell_type"] == "code"][-1]
    assert last["outputs"], f"{name}: the last cell shows nothing"
    if name == RENDERED:
        # the committed outputs are those of the committed code: every cell shows the
        # same kinds of output when it runs again
        committed = json.loads((NOTEBOOK_DIR / f"{name}.ipynb").read_text(encoding="utf-8"))
        assert _shape(nb)[1:] == _shape(committed), "re-render the notebook's outputs"


def test_a_drake_deprecation_fails_the_notebook(tmp_path):
    """The harness itself: a DrakeDeprecationWarning in a cell is an error, not a message."""
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("import os\nassert os.environ['DRAKE_SNAKE_TEST'] == '1'"),
        nbformat.v4.new_code_cell(
            "import warnings\n"
            "from pydrake.common.deprecation import DrakeDeprecationWarning\n"
            "warnings.warn('old API', DrakeDeprecationWarning)\n"
            "print('not reached')"
        ),
    ]
    path = tmp_path / "deprecated.ipynb"
    nbformat.write(nb, path)
    proc, executed = execute_notebook(path, tmp_path)
    assert proc.returncode != 0
    outputs = _outputs(executed)
    assert any(o.get("ename") == "DrakeDeprecationWarning" for o in outputs), outputs
    printed = "".join("".join(o.get("text", "")) for o in outputs if o["output_type"] == "stream")
    assert "not reached" not in printed
