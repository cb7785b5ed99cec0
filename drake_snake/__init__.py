"""drake_snake: SCFABRIK inverse kinematics for hyper-redundant arms, as a Drake block.

The solver core (``SnakeArm``; ``SerialChain``, any other snake robot; ``Solver``,
``solve``, ``track``, ``Pipe``) imports no Drake; the
Drake block (``ScfabrikController``, ``MakeSnakeStation``, ``Scenario``,
``load_scenario``) is imported on first use.
"""

import importlib
from typing import Any

from drake_snake.arm import SnakeArm
from drake_snake.chain import SerialChain
from drake_snake.insertion import InsertionResult, insert
from drake_snake.pipe import Pipe
from drake_snake.solvers import (
    DlsOptions,
    DrakeIkLeanOptions,
    DrakeIkOptions,
    FabrikOptions,
    IkResult,
    ImprovedOptions,
    Obstacles,
    ScfabrikOptions,
    Solver,
    Status,
    TwoLayerOptions,
    solve,
)
from drake_snake.tracking import TrackResult, track

#: names served lazily, so that ``import drake_snake`` does not load pydrake
_LAZY = {
    "ScfabrikController": "drake_snake.controller",
    "InsertionController": "drake_snake.controller",
    "ControllerParams": "drake_snake.command",
    "ControllerStatus": "drake_snake.controller",
    "InsertionParams": "drake_snake.command",
    "ScfabrikParams": "drake_snake.command",
    "MakeSnakeStation": "drake_snake.station",
    "Scenario": "drake_snake.scenario",
    "load_scenario": "drake_snake.scenario",
    "add_arm": "drake_snake.model",
    "read_arm": "drake_snake.model",
    # behind SnakeArm.from_plant and SerialChain.from_plant (reading a plant is
    # model.py's alone: the arm models import no Drake and not model.py)
    "arm_from_plant": "drake_snake.model",
    "chain_from_plant": "drake_snake.model",
}

__all__ = [
    "ControllerParams",
    "ControllerStatus",
    "DlsOptions",
    "DrakeIkLeanOptions",
    "DrakeIkOptions",
    "FabrikOptions",
    "IkResult",
    "ImprovedOptions",
    "InsertionController",
    "InsertionParams",
    "InsertionResult",
    "MakeSnakeStation",
    "Obstacles",
    "Pipe",
    "Scenario",
    "ScfabrikController",
    "ScfabrikOptions",
    "ScfabrikParams",
    "SerialChain",
    "SnakeArm",
    "Solver",
    "Status",
    "TrackResult",
    "TwoLayerOptions",
    "add_arm",
    "arm_from_plant",
    "chain_from_plant",
    "insert",
    "load_scenario",
    "read_arm",
    "solve",
    "track",
]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'drake_snake' has no attribute {name!r}")
