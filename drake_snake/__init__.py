"""drake_snake: SCFABRIK inverse kinematics for hyper-redundant arms, as a Drake block."""

from drake_snake.arm import SnakeArm
from drake_snake.solvers import IkResult, Obstacles, Status, solve

__all__ = ["IkResult", "Obstacles", "SnakeArm", "Status", "solve"]
__version__ = "0.1.0"
