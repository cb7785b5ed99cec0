"""The built wheel carries the models, and package:// URLs resolve from it; installed
into a clean virtualenv it brings only the runtime dependencies, imports, and runs the
demo; the sdist carries the test suite, which runs from it.

Builds a wheel from a copy of the source tree (no network, no build isolation),
checks its contents, then imports drake_snake from the unpacked wheel alone in a
subprocess (``python -S``: no site-packages hooks, so no editable install can
answer instead) and loads the arm through ``package://drake_snake/snake_arm.sdf``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import textwrap
import zipfile
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.packaging

_NOT_SOURCE = shutil.ignore_patterns(
    ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache",
    ".ruff_cache", "out", "*.nbi", "*.nbc", "_build",
)  # fmt: skip


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """Path of a wheel built from a copy of the repository."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    # a copy: building in the checkout would write build/ and *.egg-info there
    shutil.copytree(REPO_ROOT, src, ignore=_NOT_SOURCE)
    out = tmp / "dist"
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
           "--no-index", "--no-cache-dir", "-q", "-w", str(out), str(src)]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (path,) = out.glob("drake_snake-*.whl")
    return path


def test_wheel_contains_models_and_diagrams(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "drake_snake/models/package.xml" in names
    assert "drake_snake/models/snake_arm.sdf" in names
    for path in sorted((wheel.parent.parent / "src" / "diagrams").glob("*.yaml")):
        assert f"drake_snake/diagrams/{path.name}" in names


def test_wheel_contains_every_module(wheel):
    # a subpackage missing from pyproject's package list would silently drop out
    names = set(zipfile.ZipFile(wheel).namelist())
    src = wheel.parent.parent / "src"  # the copy the wheel was built from
    for path in sorted((src / "drake_snake").rglob("*.py")):
        rel = path.relative_to(src).as_posix()
        assert rel in names, f"{rel} is not in the wheel"


def test_wheel_declares_console_script(wheel):
    with zipfile.ZipFile(wheel) as zf:
        (entry_points,) = [n for n in zf.namelist() if n.endswith(".dist-info/entry_points.txt")]
        text = zf.read(entry_points).decode()
    assert "drake-snake = drake_snake.cli:main" in text


_CHECK = textwrap.dedent(
    """
    import importlib.resources, json, sys
    import drake_snake
    from drake_snake.model import PAPER_SDF_URL, add_arm
    from drake_snake.resources import add_package, models_dir
    from pydrake.multibody.parsing import PackageMap
    from pydrake.multibody.plant import MultibodyPlant

    package_map = add_package(PackageMap.MakeEmpty())
    plant = MultibodyPlant(0.0)
    instance = add_arm(plant)
    plant.Finalize()
    print(json.dumps({
        "package": drake_snake.__file__,
        "models_dir": str(models_dir()),
        "resources_files": str(importlib.resources.files("drake_snake.models")),
        "resolved": package_map.ResolveUrl(PAPER_SDF_URL),
        "num_positions": plant.num_positions(),
        "num_actuators": plant.num_actuators(),
        "model": plant.GetModelInstanceName(instance),
    }))
    """
)


def test_package_url_resolves_from_unpacked_wheel(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    # drake, numpy (and numba) come from this interpreter's site-packages, as plain
    # directories on PYTHONPATH; -S skips the .pth files, so the editable install
    # of the checkout is not on the path
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), *sorted(deps)]))
    proc = subprocess.run(
        [sys.executable, "-S", "-c", _CHECK],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    site = site.resolve()
    assert Path(info["package"]).resolve().is_relative_to(site)
    assert Path(info["models_dir"]).resolve() == site / "drake_snake" / "models"
    assert Path(info["resources_files"]).resolve() == site / "drake_snake" / "models"
    assert Path(info["resolved"]).resolve() == site / "drake_snake" / "models" / "snake_arm.sdf"
    assert info["num_positions"] == 20 and info["num_actuators"] == 20
    assert info["model"] == "snake_arm"


def test_wheel_is_typed_and_licensed(wheel):
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        (metadata,) = [n for n in names if n.endswith(".dist-info/METADATA")]
        text = zf.read(metadata).decode()
    assert "drake_snake/py.typed" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "License-Expression: BSD-3-Clause" in text
    import drake_snake

    assert f"Version: {drake_snake.__version__}" in text  # the one place it is written


def _tracked_files():
    """The repository's files as git sees them (None outside a git checkout)."""
    proc = subprocess.run(
        ["git", "ls-files"], cwd=REPO_ROOT, capture_output=True, text=True, check=False
    )
    return proc.stdout.split() if proc.returncode == 0 and proc.stdout else None


@pytest.fixture(scope="module")
def sdist(tmp_path_factory):
    """The unpacked sdist built from a copy of the repository."""
    tmp = tmp_path_factory.mktemp("sdist")
    src = tmp / "src"
    shutil.copytree(REPO_ROOT, src, ignore=_NOT_SOURCE)
    code = "import sys; from setuptools import build_meta as b; print(b.build_sdist(sys.argv[1]))"
    proc = subprocess.run(
        [sys.executable, "-c", code, str(tmp / "dist")],
        cwd=src,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (archive,) = (tmp / "dist").glob("drake_snake-*.tar.gz")
    with tarfile.open(archive) as tf:
        tf.extractall(tmp / "unpacked", filter="data")
    (root,) = (tmp / "unpacked").iterdir()
    return root


def test_sdist_carries_the_tests_and_what_they_read(sdist):
    for rel in ("tests/conftest.py", "LICENSE", "CHANGELOG.md", "README.md",
                "docs/images/demo.png", "models/package.xml", "drake_snake/py.typed"):  # fmt: skip
        assert (sdist / rel).is_file(), rel
    tracked = _tracked_files()
    if tracked is not None:
        for rel in tracked:
            if rel.startswith(("tests/", "notebooks/", "diagrams/", "models/", "drake_snake/")):
                assert (sdist / rel).is_file(), f"{rel} is not in the sdist"


def test_sdist_test_suite_runs_from_the_sdist(sdist):
    """pytest in the unpacked sdist, importing drake_snake from there (``python -S``: no
    .pth hooks, so the editable install of the checkout cannot answer instead); the
    tests picked use conftest.py's fixtures."""
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(sdist), *sorted(deps)]))
    where = subprocess.run(
        [sys.executable, "-S", "-c", "import drake_snake; print(drake_snake.__file__)"],
        cwd=sdist, env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert where.returncode == 0, where.stderr
    assert Path(where.stdout.strip()).resolve().is_relative_to(sdist.resolve())
    proc = subprocess.run(
        [sys.executable, "-S", "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "tests/test_arm.py", "tests/test_scenario.py"],
        cwd=sdist, env=env, capture_output=True, text=True, check=False, timeout=1200,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert " passed" in proc.stdout and "error" not in proc.stdout.lower()


# ---------------------------------------------------------------------- a clean virtualenv
#: what `pip install drake_snake-*.whl` may bring into a clean virtualenv: the runtime
#: dependencies and theirs, never the test or dev tool chain
_NOT_RUNTIME = ("pytest", "hypothesis", "manipulation", "nbconvert", "ipykernel", "ruff", "mypy",
                "sphinx")  # fmt: skip


def _clean_env():
    """The environment without what would put the checkout or its caches on the path."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR")}
    env.pop("VIRTUAL_ENV", None)
    return env


@pytest.fixture(scope="module")
def clean_venv(wheel, tmp_path_factory):
    """bin/ of a fresh virtualenv (no system site-packages) holding the wheel and only
    what pip pulls in for it. Costs a download of the runtime dependencies (about 640 MB
    installed; 42 s at load 5 on 2 cores)."""
    venv = tmp_path_factory.mktemp("venv") / "venv"
    env = _clean_env()
    made = subprocess.run(
        [sys.executable, "-m", "venv", str(venv)], capture_output=True, text=True, env=env
    )
    assert made.returncode == 0, made.stderr
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "-q", str(wheel)]
    proc = subprocess.run(pip, capture_output=True, text=True, env=env, timeout=1800)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return venv / "bin"


def test_the_wheel_in_a_clean_venv_holds_only_the_runtime(clean_venv):
    proc = subprocess.run(
        [str(clean_venv / "python"), "-m", "pip", "list", "--format=json"],
        capture_output=True, text=True, env=_clean_env(), check=True,
    )  # fmt: skip
    names = {p["name"].lower() for p in json.loads(proc.stdout)}
    assert {"drake-snake", "drake", "numpy", "numba", "matplotlib"} <= names
    assert not names & set(_NOT_RUNTIME), sorted(names & set(_NOT_RUNTIME))


def test_the_wheel_in_a_clean_venv_imports_and_runs_the_demo(clean_venv, tmp_path):
    env = _clean_env()
    where = subprocess.run(
        [str(clean_venv / "python"), "-c",
         "import sys, drake_snake; print(drake_snake.__file__); print('pydrake' in sys.modules)"],
        cwd=tmp_path, capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert where.returncode == 0, where.stderr
    file, loaded_pydrake = where.stdout.split()
    assert Path(file).resolve().is_relative_to(clean_venv.parent.resolve())
    assert loaded_pydrake == "False"  # the Drake side is imported on first use
    # the console script, as a user runs it first: the kernels compile (and say so)
    demo = subprocess.run(
        [str(clean_venv / "drake-snake"), "demo", "--duration", "1", "--no-progress"],
        cwd=tmp_path, capture_output=True, text=True, env=env, timeout=1800,
    )  # fmt: skip
    assert demo.returncode == 0, demo.stdout[-3000:] + demo.stderr[-3000:]
    assert "compiling the SCFABRIK solver kernels once" in demo.stderr
    assert "compiled the SCFABRIK solver kernels in" in demo.stderr
    assert "SceneGraph min clearance" in demo.stdout
    assert (tmp_path / "out" / "demo.html").stat().st_size > 10_000
    assert (tmp_path / "out" / "joint_angles.png").read_bytes()[:4] == b"\x89PNG"
