"""docs/ARCHITECTURE.md is the map of the package: every module it names exists and
imports, every module of the package is on it, and every ``module.name`` it cites is
defined there."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TEXT = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
#: every path in backticks: `drake_snake/solvers/refine.py`, `benchmarks/insertion.py`
NAMED = sorted(set(re.findall(r"`((?:drake_snake|benchmarks)/[\w/]+\.py)`", TEXT)))
PACKAGE = sorted(
    str(p.relative_to(ROOT))
    for p in (ROOT / "drake_snake").rglob("*.py")
    if p.name != "__main__.py" and (p.name != "__init__.py" or p.parent.name == "bench")
)


def _module(path):
    return path[: -len(".py")].removesuffix("/__init__").replace("/", ".")


def test_the_map_names_modules():
    assert len(NAMED) >= 40


@pytest.mark.parametrize("path", NAMED)
def test_every_named_module_exists_and_imports(path):
    assert (ROOT / path).is_file(), f"docs/ARCHITECTURE.md names {path}, which does not exist"
    if path.startswith("drake_snake/"):
        importlib.import_module(_module(path))


def test_every_module_of_the_package_is_on_the_map():
    missing = [p for p in PACKAGE if p not in NAMED]
    assert not missing, f"not in docs/ARCHITECTURE.md: {missing}"


def test_every_cited_name_is_defined_in_its_module():
    short = {}
    for path in NAMED:
        if path.startswith("drake_snake/"):
            name = _module(path)
            short.setdefault(name.rsplit(".", 1)[-1], name)
    cited = set(re.findall(r"`([a-z_]+)\.([A-Za-z_]\w*)`", TEXT))
    checked = 0
    for mod, attr in sorted(cited):
        if mod not in short or attr == "py":
            continue
        module = importlib.import_module(short[mod])
        assert hasattr(module, attr), f"docs/ARCHITECTURE.md cites {mod}.{attr}, not defined"
        checked += 1
    assert checked >= 3
