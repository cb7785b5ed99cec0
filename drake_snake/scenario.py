"""Scenario data (issue 4 §4; paper §5.3-5.4): arm, pipe, obstacles, targets, controller.

Every scenario is data: a YAML file loaded with ``pydrake.common.yaml.yaml_load_typed``
into the :class:`Scenario` dataclass (unknown keys are rejected, naming them). SI
units throughout (metres, radians); poses in the world frame W unless stated.

Frames: the arm's base B sits at ``X_WB`` (``arm.base_xyz``, ``arm.base_rpy``); the
pipe centerline is given in W and :meth:`Scenario.make_pipe` expresses it in B (what
the solver takes); the targets X_WT are in W.

Roll convention of the "centerline" and "roll_in_place" targets: the tool x axis is
the centerline tangent; roll 0 is the frame carried along the centerline without
twist (parallel transport, :func:`transported_frames`), starting at the pipe's mouth
from the base's y axis projected normal to the entry direction. For a pipe that
bends in the base's x-y plane this is the frame a yaw-only arm would have.
"""

# no `from __future__ import annotations`: yaml_load_typed reads the field types at runtime

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_snake.arm import SnakeArm, check_finite_array, finite_scalar
from drake_snake.pipe import Pipe
from drake_snake.resources import diagrams_dir

__all__ = [
    "ArmConfig",
    "ControllerParams",
    "ObstacleConfig",
    "PipeConfig",
    "Scenario",
    "TargetsConfig",
    "builtin_scenario_names",
    "load_scenario",
    "pose_from_xyz_rpy",
    "scenario_dir",
    "transported_frames",
]

TARGET_KINDS = ("centerline", "roll_in_place", "poses")
OBSTACLE_SHAPES = {"box": 3, "sphere": 1, "cylinder": 2}


@dataclass
class ArmConfig:
    """The snake arm (paper §2.1, Table II) and where its base B stands in the world.

    ``joint_limit`` is a symmetric +-limit on every joint (rad); ``base_xyz`` and
    ``base_rpy`` (roll, pitch, yaw about fixed x, y, z; rad) give X_WB.
    """

    n_modules: int = 10
    link_length: float = 0.2
    link_radius: float = 0.0275
    joint_limit: float = 0.7853981633974483
    base_xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    base_rpy: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def X_WB(self):
        """The base pose in the world, 4x4."""
        return pose_from_xyz_rpy(self.base_xyz, self.base_rpy, "arm.base")

    def make_arm(self):
        """The :class:`SnakeArm` this describes (ValueError on bad values)."""
        lim = _number("arm.joint_limit", self.joint_limit)
        if not lim > 0.0:
            raise ValueError(f"arm.joint_limit must be positive, got {self.joint_limit!r}")
        return SnakeArm(
            self.n_modules, self.link_length, self.link_radius, -lim, lim, X_WB=self.X_WB()
        )


@dataclass
class PipeConfig:
    """A pipe (:class:`drake_snake.Pipe`) given in the world frame.

    ``centerline``: (k, 3) polyline, k >= 2; its first point is the pipe's mouth (the
    entry plane passes through it, normal to the first segment). ``radius`` is the
    bore radius; ``blend_radius > 0`` rounds every interior corner with an arc of that
    radius.
    """

    centerline: list[list[float]] = field(default_factory=list)
    radius: float = 0.14
    blend_radius: float = 0.0

    def make_pipe_world(self):
        """The pipe expressed in the world frame W."""
        return Pipe(self.centerline, self.radius, self.blend_radius)


@dataclass
class ObstacleConfig:
    """An extra obstacle in the world: ``shape`` "box" (size [lx, ly, lz]), "sphere"
    (size [r]) or "cylinder" (size [r, length], axis = its z), at pose (xyz, rpy)."""

    name: str = "obstacle"
    shape: str = "box"
    size: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.1])
    xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def X_WO(self):
        """The obstacle's pose in the world, 4x4."""
        return pose_from_xyz_rpy(self.xyz, self.rpy, f"obstacle {self.name!r}")

    def validate(self):
        """ValueError if the shape or its size is not one of the supported kinds."""
        if self.shape not in OBSTACLE_SHAPES:
            raise ValueError(
                f"obstacle {self.name!r} shape must be one of {sorted(OBSTACLE_SHAPES)}, "
                f"got {self.shape!r}"
            )
        size = check_finite_array(f"obstacle {self.name!r} size", self.size)
        if size.shape != (OBSTACLE_SHAPES[self.shape],) or np.any(size <= 0.0):
            raise ValueError(
                f"obstacle {self.name!r} ({self.shape}) size must be "
                f"{OBSTACLE_SHAPES[self.shape]} positive numbers, got {list(self.size)}"
            )
        self.X_WO()


@dataclass
class TargetsConfig:
    """The tool waypoints X_WT, made by :meth:`Scenario.make_targets`.

    ``kind``:
      * "centerline": ``count`` poses at arc lengths ``linspace(s_start, s_end, count)``
        of the pipe's (smooth) centerline, x axis along the tangent, constant ``roll``
        about it (see the module docstring for roll 0);
      * "roll_in_place": ``count`` poses all at arc length ``s_start``, the roll going
        ``roll_start -> roll_end -> roll_start`` linearly (a triangle in the waypoint
        index; with an odd count the middle waypoint is exactly ``roll_end``);
      * "poses": the explicit list ``poses`` of [x, y, z, roll, pitch, yaw] (world).
    """

    kind: str = "centerline"
    s_start: float = 0.0
    s_end: float = 0.0
    count: int = 50
    roll: float = 0.0
    roll_start: float = 0.0
    roll_end: float = 0.0
    poses: list[list[float]] = field(default_factory=list)


@dataclass
class ControllerParams:
    """Parameters of ScfabrikController: the solve() arguments it uses, the SceneGraph
    obstacle query distance, whether it warm-starts from measured q (drake#9773:
    by default it warm-starts from its own state) and uses the analytic pipe, and the
    joint speed limit of its commands (rad/s: each update moves every commanded joint
    by at most ``max_joint_speed * time_step``).

    The controller validates and copies them when it is built; to change them, build a
    new controller."""

    method: str = "scfabrik"
    mode: str = "pose"
    tol_position: float = 1e-5
    tol_orientation: float = 1.7453292519943296e-4
    max_iterations: int = 400
    clearance_margin: float = 0.005
    influence_distance: float = 0.05
    use_q_measured: bool = False
    use_pipe: bool = True
    max_joint_speed: float = 1.0

    def validate(self):
        """ValueError naming the first bad parameter."""
        from drake_snake.solvers import METHODS, MODES

        if self.method not in METHODS:
            raise ValueError(f"controller.method must be one of {sorted(METHODS)}")
        if self.mode not in MODES:
            raise ValueError(f"controller.mode must be one of {MODES}, got {self.mode!r}")
        for name in ("tol_position", "tol_orientation", "influence_distance", "max_joint_speed"):
            if not _number(f"controller.{name}", getattr(self, name)) > 0.0:
                raise ValueError(f"controller.{name} must be positive")
        if not _number("controller.clearance_margin", self.clearance_margin) >= 0.0:
            raise ValueError("controller.clearance_margin must be >= 0")
        if isinstance(self.max_iterations, bool) or int(self.max_iterations) < 1:
            raise ValueError("controller.max_iterations must be a positive integer")
        for name in ("use_q_measured", "use_pipe"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"controller.{name} must be a bool, got {getattr(self, name)!r}")


@dataclass
class Scenario:
    """One run: arm, optional pipe, obstacles, targets, controller and timing.

    Timing: the target source holds the first waypoint for ``settle_time`` s, then
    spends ``segment_duration`` s on each following waypoint, so waypoint i is reached
    at :meth:`waypoint_times` ``[i] = settle_time + i * segment_duration`` and the run
    lasts :meth:`duration` s.
    """

    name: str = "curved_pipe"
    arm: ArmConfig = field(default_factory=ArmConfig)
    pipe: PipeConfig | None = None
    obstacles: list[ObstacleConfig] = field(default_factory=list)
    targets: TargetsConfig = field(default_factory=TargetsConfig)
    controller: ControllerParams = field(default_factory=ControllerParams)
    controller_period: float = 0.01
    plant_time_step: float = 0.001
    segment_duration: float = 0.1
    settle_time: float = 0.5

    # ------------------------------------------------------------------ builders
    def make_arm(self):
        """The :class:`SnakeArm`, with X_WB from ``arm.base_xyz`` / ``arm.base_rpy``."""
        return self.arm.make_arm()

    def make_pipe_world(self):
        """The :class:`Pipe` in the world frame W (for drawing), or None without a pipe."""
        return None if self.pipe is None else self.pipe.make_pipe_world()

    def make_pipe(self):
        """The :class:`Pipe` in the arm's base frame B (what solve() takes), or None."""
        if self.pipe is None:
            return None
        X_BW = np.linalg.inv(self.arm.X_WB())
        pts = check_finite_array("pipe.centerline", self.pipe.centerline)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"pipe.centerline must have shape (k, 3), got {pts.shape}")
        pts_B = pts @ X_BW[:3, :3].T + X_BW[:3, 3]
        return Pipe(pts_B, self.pipe.radius, self.pipe.blend_radius)

    def make_targets(self):
        """The tool waypoints X_WT in the world, (N, 4, 4)."""
        t = self.targets
        kind = t.kind
        if kind not in TARGET_KINDS:
            raise ValueError(f"targets.kind must be one of {TARGET_KINDS}, got {kind!r}")
        count = _count("targets.count", t.count)
        if kind == "poses":
            rows = check_finite_array("targets.poses", t.poses)
            if rows.ndim != 2 or rows.shape[1] != 6 or rows.shape[0] < 1:
                raise ValueError(
                    "targets.poses must be a non-empty list of [x, y, z, roll, pitch, yaw], "
                    f"got shape {rows.shape}"
                )
            return np.array([pose_from_xyz_rpy(r[:3], r[3:], "targets.poses") for r in rows])
        pipe = self.make_pipe_world()
        if pipe is None:
            raise ValueError(f"targets.kind {kind!r} needs a pipe (scenario {self.name!r})")
        s_start = self._arc_length("targets.s_start", t.s_start, pipe)
        if kind == "centerline":
            s_end = self._arc_length("targets.s_end", t.s_end, pipe)
            s = np.linspace(s_start, s_end, count)
            roll = np.full(count, _number("targets.roll", t.roll))
        else:
            r0 = _number("targets.roll_start", t.roll_start)
            r1 = _number("targets.roll_end", t.roll_end)
            u = np.linspace(0.0, 1.0, count)
            s = np.full(count, s_start)
            roll = r0 + (r1 - r0) * (1.0 - np.abs(2.0 * u - 1.0))
        R = transported_frames(pipe, s, self.arm.X_WB()[:3, 1])
        X = np.tile(np.eye(4), (count, 1, 1))
        for i in range(count):
            X[i, :3, 3] = pipe.point_at(s[i])[0]
            X[i, :3, :3] = R[i] @ _rot_x(roll[i])
        return X

    @staticmethod
    def _arc_length(name, value, pipe):
        s = _number(name, value)
        if not 0.0 <= s <= pipe.length:
            raise ValueError(f"{name} must lie in [0, {pipe.length:.6g}] (the pipe's length)")
        return s

    # ------------------------------------------------------------------ timing
    def waypoint_times(self):
        """When the target source reaches each waypoint (s), (N,)."""
        n = self.make_targets().shape[0]
        self._check_timing()
        return self.settle_time + self.segment_duration * np.arange(n)

    def duration(self):
        """Total run time: ``settle_time + (N - 1) * segment_duration`` (s)."""
        return float(self.waypoint_times()[-1])

    def _check_timing(self):
        for name in ("controller_period", "plant_time_step", "segment_duration"):
            if not _number(name, getattr(self, name)) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not _number("settle_time", self.settle_time) >= 0.0:
            raise ValueError(f"settle_time must be >= 0, got {self.settle_time!r}")

    def validate(self):
        """Build everything once; ValueError naming the first bad field."""
        self.make_arm()
        self.make_pipe()
        for o in self.obstacles:
            o.validate()
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ValueError(f"obstacle names must be unique, got {names}")
        self.controller.validate()
        self.make_targets()
        self._check_timing()
        return self


# ---------------------------------------------------------------------- loading
def scenario_dir():
    """The folder of the built-in scenario YAMLs (the repo's ``diagrams/``)."""
    return diagrams_dir()


def builtin_scenario_names():
    """Names of the built-in scenarios (the YAML files in :func:`scenario_dir`), sorted."""
    return sorted(p.stem for p in Path(scenario_dir()).glob("*.yaml"))


def load_scenario(path_or_name):
    """A :class:`Scenario` from a YAML file, or a built-in one by bare name ("curved_pipe").

    Unknown or mistyped keys, and values that do not build (see
    :meth:`Scenario.validate`), are a ValueError that names them.
    """
    from pydrake.common.yaml import yaml_load_typed

    text = str(path_or_name)
    path = Path(text)
    if path.suffix not in (".yaml", ".yml") and path.parent == Path("."):
        names = builtin_scenario_names()
        if text not in names:
            raise ValueError(f"no built-in scenario {text!r}; the built-in ones are {names}")
        path = Path(scenario_dir()) / f"{text}.yaml"
    if not path.is_file():
        raise ValueError(f"scenario file {str(path)!r} does not exist")
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(path), defaults=Scenario())
    except (RuntimeError, TypeError, ValueError) as exc:
        raise ValueError(f"{path.name}: {exc}") from None
    try:
        return scenario.validate()
    except ValueError as exc:
        raise ValueError(f"{path.name}: {exc}") from None


# ---------------------------------------------------------------------- geometry helpers
def pose_from_xyz_rpy(xyz, rpy, name="pose"):
    """4x4 pose from a translation and Drake roll-pitch-yaw (R = Rz(y) Ry(p) Rx(r))."""
    p = check_finite_array(f"{name} xyz", xyz, (3,))
    r, pch, y = check_finite_array(f"{name} rpy", rpy, (3,))
    X = np.eye(4)
    X[:3, :3] = _rot_z(y) @ _rot_y(pch) @ _rot_x(r)
    X[:3, 3] = p
    return X


def transported_frames(pipe, s, y_hint):
    """Rotations R (N, 3, 3) along ``pipe`` at arc lengths s: x = the unit tangent,
    carried without twist (parallel transport) from the mouth, where y is ``y_hint``
    made normal to the entry direction (another axis if it is parallel to it).

    Between consecutive stations (the requested s and every line/arc boundary of the
    centerline) the frame turns by the smallest rotation taking one tangent to the
    next; on a line or within one planar arc that is exact parallel transport.
    """
    s = check_finite_array("s", s)
    y_hint = check_finite_array("y_hint", y_hint, (3,))
    x0 = pipe.point_at(0.0)[1]
    y0 = y_hint - np.dot(y_hint, x0) * x0
    if np.linalg.norm(y0) < 1e-6:
        for trial in np.eye(3):
            y0 = trial - np.dot(trial, x0) * x0
            if np.linalg.norm(y0) > 0.5:
                break
    y0 /= np.linalg.norm(y0)
    frame = np.column_stack([x0, y0, np.cross(x0, y0)])
    stations = np.unique(np.concatenate([pipe.breakpoints, np.clip(s, 0.0, pipe.length)]))
    at = {}
    tangent = x0
    for si in stations:
        t = pipe.point_at(si)[1]
        frame = _smallest_rotation(tangent, t) @ frame
        tangent = t
        at[si] = frame
    return np.array([at[si] for si in np.clip(s, 0.0, pipe.length)])


def _smallest_rotation(u, v):
    """The rotation about u x v taking unit u to unit v (identity if they are equal)."""
    w = np.cross(u, v)
    sn = float(np.linalg.norm(w))
    c = float(np.dot(u, v))
    if sn < 1e-15:
        return np.eye(3)  # no turn; a half turn cannot occur (Pipe rejects folds)
    k = w / sn
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + sn * K + (1.0 - c) * (K @ K)


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_number = finite_scalar


def _count(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)
