"""drake_snake: SCFABRIK inverse kinematics for hyper-redundant arms, as a Drake block."""

from drake_snake.arm import SnakeArm
from drake_snake.pipe import Pipe
from drake_snake.solvers import IkResult, Obstacles, Status, solve
from drake_snake.tracking import TrackResult, track

__all__ = ["IkResult", "Obstacles", "Pipe", "SnakeArm", "Status", "TrackResult", "solve", "track"]
__version__ = "0.1.0"
