"""Where the package's data lives: the arm models and the scenario YAMLs."""

from __future__ import annotations

import importlib.resources
import importlib.util
from pathlib import Path
from typing import Any

__all__ = ["PACKAGE_NAME", "add_package", "diagrams_dir", "models_dir"]

#: The name of the package in models/package.xml, i.e. the host of package:// URLs.
PACKAGE_NAME = "drake_snake"

_SOURCE_ROOT = Path(__file__).resolve().parents[1]


def _data_dir(module: str, source_folder: str) -> Path:
    """Directory of a data subpackage: the repo folder when the package is imported from
    a source checkout (so a second checkout uses its own models, not the installed
    one's), else the installed data package."""
    fallback = _SOURCE_ROOT / source_folder
    if fallback.is_dir() and (_SOURCE_ROOT / "pyproject.toml").is_file():
        return fallback
    try:
        root = importlib.resources.files(module)
    except ModuleNotFoundError:
        root = None
    if isinstance(root, Path) and root.is_dir():
        return root
    # a folder without __init__.py imports as a namespace package, for which files()
    # gives a MultiplexedPath rather than a filesystem path; its spec lists the folders
    try:
        spec = importlib.util.find_spec(module)
    except ModuleNotFoundError:
        spec = None
    for location in (spec.submodule_search_locations or []) if spec is not None else []:
        if Path(location).is_dir():
            return Path(location)
    raise FileNotFoundError(
        f"cannot find the data package {module!r}; is drake-snake installed (pip install .)?"
    )


def models_dir() -> Path:
    """The folder holding package.xml and the arm SDF (``drake_snake/models`` in the wheel)."""
    return _data_dir("drake_snake.models", "models")


def diagrams_dir() -> Path:
    """The folder holding the built-in scenario YAMLs (``drake_snake/diagrams`` in the wheel)."""
    return _data_dir("drake_snake.diagrams", "diagrams")


def add_package(package_map: Any) -> Any:
    """Register package ``drake_snake`` (models/package.xml) with a Drake PackageMap.

    After this, ``package://drake_snake/snake_arm.sdf`` resolves. Calling it again on
    the same map is harmless; a map that already knows the name at another path is
    left alone (Drake would refuse the duplicate).
    """
    if not hasattr(package_map, "Contains") or not hasattr(package_map, "AddPackageXml"):
        raise ValueError(
            f"package_map must be a pydrake PackageMap, got {type(package_map).__name__}"
        )
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(models_dir() / "package.xml"))
    return package_map
