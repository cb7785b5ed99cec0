"""mypy over the package as ``make lint`` runs it: the public modules are in pyproject's
strict list (every function annotated, every body checked) and mypy finds no error."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]

#: the modules a user calls, checked strictly
STRICT = {
    "drake_snake",
    "drake_snake.arm",
    "drake_snake.chain",
    "drake_snake.cli",
    "drake_snake.demo",
    "drake_snake.hardware_station",
    "drake_snake.insertion",
    "drake_snake.model",
    "drake_snake.pipe",
    "drake_snake.progress",
    "drake_snake.resources",
    "drake_snake.rotation",
    "drake_snake.scenario",
    "drake_snake.solvers",
    "drake_snake.solvers.baselines.*",
    "drake_snake.solvers.options",
    "drake_snake.solvers.solver",
    "drake_snake.solvers.types",
    "drake_snake.tracking",
    "drake_snake.validation",
    "drake_snake.visualization",
    "drake_snake.winding",
}


def test_the_public_modules_are_in_the_strict_list():
    tomllib = pytest.importorskip("tomllib")
    config = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    strict = [
        o
        for o in config["overrides"]
        if o.get("disallow_untyped_defs") and o.get("check_untyped_defs")
    ]
    assert len(strict) == 1
    assert strict[0].get("disallow_incomplete_defs")
    missing = STRICT - set(strict[0]["module"])
    assert not missing, f"not checked strictly: {sorted(missing)}"


def test_mypy_finds_no_error():
    pytest.importorskip("mypy")
    proc = subprocess.run(
        [sys.executable, "-m", "mypy"],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Success: no issues found" in proc.stdout
