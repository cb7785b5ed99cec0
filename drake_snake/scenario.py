"""Scenario data (paper §5.3-5.4): arm, pipe, obstacles, targets, controller, and Drake's
own configuration of the plant, the simulator and the visualization.

A scenario is a YAML file loaded with ``pydrake.common.yaml.yaml_load_typed`` into the
:class:`Scenario` dataclass. It embeds Drake's config structs as they are
(``directives`` of extra models, ``plant_config``, ``simulator_config``,
``visualization``) and Drake's transform schema (``pydrake.common.schema.Transform``:
``{translation: [x, y, z], rotation: !Rpy {deg: [r, p, y]}}``) for every pose; the
arm, pipe, obstacles, targets and controller are typed dataclasses. An unknown key
anywhere is a ValueError naming its full path (``arm.n_modulez``). SI units
throughout (metres, radians); poses in the world frame W unless stated. As Drake's
``!Rpy {deg: ...}`` does for rotations, every angle field may be given in degrees
instead, as ``<field>_deg`` (:data:`DEGREE_FIELDS`: ``arm.joint_limit_deg``,
``targets.roll_deg``, ``controller.tol_orientation_deg``, ...); an angle out of its
range (a joint limit above pi, a tolerance above a half turn) is a ValueError that
suggests the degrees it probably was.

Frames: the arm's base B sits at ``arm.X_WB``; the pipe centerline is given in W and
:meth:`Scenario.make_pipe` expresses it in B (what the solver takes); the targets
X_WT are in W.

One file for both worlds: a file whose top level holds ``drake_snake:`` (this
package's fields) beside one HardwareStation scenario (manipulation's
``LoadScenario(filename=..., scenario_name=...)`` format: ``directives``,
``model_drivers``, ``plant_config``, ...) is read by :func:`load_scenario` too: the
arm is the station's model added from ``package://drake_snake/...`` and its base pose
is the station's weld of ``<arm>::base`` to the world; the station's other directives
are more models, and its ``plant_config``, ``simulator_config`` and ``visualization``
are used when it gives them. :mod:`drake_snake.hardware_station` builds the
HardwareStation side from the same file.

Roll convention of the "centerline" and "roll_in_place" targets: the tool x axis is
the centerline tangent; roll 0 is the frame carried along the centerline without
twist (parallel transport, :func:`transported_frames`), starting at the pipe's mouth
from the base's y axis projected normal to the entry direction. For a pipe that
bends in the base's x-y plane this is the frame a yaw-only arm would have.
"""

# no `from __future__ import annotations`: yaml_load_typed reads the field types at runtime

import collections.abc
import dataclasses
import math
import re
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig
from pydrake.visualization import VisualizationConfig

from drake_snake.arm import SnakeArm, check_finite_array, finite_scalar
from drake_snake.chain import SerialChain
from drake_snake.command import ControllerParams
from drake_snake.pipe import Pipe, transported_frames
from drake_snake.resources import diagrams_dir
from drake_snake.rotation import pose_from_xyz_rpy, rot_x
from drake_snake.validation import check_angle
from drake_snake.validation import is_real as _real

__all__ = [
    "ArmConfig",
    "ControllerParams",
    "DEGREE_FIELDS",
    "ObstacleConfig",
    "PipeConfig",
    "Scenario",
    "TargetsConfig",
    "builtin_scenario_names",
    "load_scenario",
    "SNAKE_KEY",
    "pose_from_xyz_rpy",
    "scenario_dir",
    "station_file_parts",
    "transform_matrix",
    "transported_frames",
]

TARGET_KINDS = ("centerline", "roll_in_place", "poses", "insertion")
#: the key of this package's part in a scenario file shared with a HardwareStation
SNAKE_KEY = "drake_snake"
#: the HardwareStation scenario fields that this package reads from such a file
_STATION_CONFIGS = ("plant_config", "simulator_config", "visualization")
#: The obstacle shapes and how many numbers each one's ``size`` holds.
OBSTACLE_SHAPES = {"box": 3, "sphere": 1, "cylinder": 2}


def transform_matrix(name: str, transform: Transform) -> np.ndarray:
    """The 4x4 pose of a deterministic ``schema.Transform`` given in the world frame.

    ValueError naming ``name`` when it is random (a Uniform/Gaussian rotation or
    translation), is relative to another frame than the world, or not finite.
    """
    if not isinstance(transform, Transform):
        raise ValueError(f"{name} must be a pydrake.common.schema.Transform")
    if transform.base_frame not in (None, "", "world"):
        raise ValueError(
            f"{name} must be given in the world frame, got base_frame {transform.base_frame!r}"
        )
    if not transform.IsDeterministic():
        raise ValueError(f"{name} must be deterministic (no random translation or rotation)")
    X = transform.GetDeterministicValue().GetAsMatrix4()
    return check_finite_array(name, X, (4, 4))


def _transform(X: Any) -> Transform:
    """A ``schema.Transform`` from a RigidTransform or 4x4 matrix (for code, not YAML)."""
    from pydrake.math import RigidTransform

    return Transform(RigidTransform(np.asarray(X, dtype=float)))


@dataclass
class ArmConfig:
    """The snake arm (paper §2.1, Table II) and where its base B stands in the world.

    ``joint_limit`` is a symmetric +-limit on every joint (rad, in (0, pi]; in YAML
    ``joint_limit_deg`` gives it in degrees); ``X_WB`` (Drake's
    transform schema) is the base pose in the world. ``feed_range: [lo, hi]`` (m) puts
    the base on a feed along its own x axis (:class:`SnakeArm`'s ``feed_range``; X_WB is
    then the base at zero feed); None is a fixed base.


    ``model`` (a ``package://`` URL or a file path of a URDF / SDFormat model) puts
    that robot in the station instead: its body ``root`` is welded at ``X_WB``, and the
    arm is read from the plant (:func:`drake_snake.model.read_arm`: a SerialChain for
    any serial chain of revolute or universal joints, the tool frame ``tool_frame``,
    link radii from its collision shapes); the paper-arm fields are then unused.
    """

    n_modules: int = 10
    link_length: float = 0.2
    link_radius: float = 0.0275
    joint_limit: float = 0.7853981633974483
    X_WB: Transform = field(default_factory=Transform)
    feed_range: list[float] | None = None
    model: str | None = None
    root: str = "base"
    tool_frame: str = "tool"

    def base_pose(self) -> np.ndarray:
        """The base pose X_WB in the world, 4x4."""
        return transform_matrix("arm.X_WB", self.X_WB)

    def make_arm(self) -> SnakeArm | SerialChain:
        """The :class:`SnakeArm` this describes, or the arm of ``model`` read from a plant
        (ValueError on bad values)."""
        if self.model is not None:
            return _model_arm(self)
        lim = _number("arm.joint_limit", self.joint_limit)
        if not lim > 0.0:
            raise ValueError(f"arm.joint_limit must be positive, got {self.joint_limit!r}")
        # a Hooke joint turns at most a half turn either way
        check_angle("arm.joint_limit", lim, math.pi, 0.0)
        feed = None
        if self.feed_range is not None:
            feed = check_finite_array("arm.feed_range", self.feed_range)
            if feed.shape != (2,) or feed[0] > feed[1]:
                raise ValueError(
                    f"arm.feed_range must be [lo, hi] with lo <= hi, got {list(self.feed_range)}"
                )
        return SnakeArm(
            self.n_modules,
            self.link_length,
            self.link_radius,
            -lim,
            lim,
            X_WB=self.base_pose(),
            feed_range=feed,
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

    def make_pipe_world(self) -> Pipe:
        """The pipe expressed in the world frame W."""
        return Pipe(self.centerline, self.radius, self.blend_radius)


@dataclass
class ObstacleConfig:
    """An extra obstacle in the world: ``shape`` "box" (size [lx, ly, lz]), "sphere"
    (size [r]) or "cylinder" (size [r, length], axis = its z), at pose ``X_WO``."""

    name: str = "obstacle"
    shape: str = "box"
    size: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.1])
    X_WO: Transform = field(default_factory=Transform)

    def pose(self) -> np.ndarray:
        """The obstacle's pose X_WO in the world, 4x4."""
        return transform_matrix(f"obstacle {self.name!r} X_WO", self.X_WO)

    @property
    def xyz(self) -> list[float]:
        """The translation of X_WO (m)."""
        return self.pose()[:3, 3].tolist()

    @property
    def rpy(self) -> list[float]:
        """The rotation of X_WO as Drake roll-pitch-yaw angles (rad)."""
        from pydrake.math import RollPitchYaw, RotationMatrix

        return RollPitchYaw(RotationMatrix(self.pose()[:3, :3])).vector().tolist()

    def validate(self) -> None:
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
        self.pose()


def _snake_arm(scenario: "Scenario", what: str) -> SnakeArm:
    """The scenario's arm, which ``what`` needs to be the paper-convention SnakeArm."""
    arm = scenario.make_arm()
    if not isinstance(arm, SnakeArm):
        raise ValueError(
            f"{what} serves the paper-convention arm of arm.n_modules/link_length/...; "
            f"arm.model {scenario.arm.model!r} is a {type(arm).__name__}"
        )
    return arm


def _model_arm(config: ArmConfig) -> SnakeArm | SerialChain:
    """The arm of ``config.model`` welded at ``config.X_WB``, read from a scratch plant."""
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from drake_snake.model import add_arm_model, read_arm

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    instance = add_arm_model(plant, typing.cast(str, config.model), config.root, config.base_pose())
    plant.Finalize()
    return read_arm(plant, instance, scene_graph=scene_graph, tool_frame=config.tool_frame)


@dataclass
class TargetsConfig:
    """The tool waypoints X_WT, made by :meth:`Scenario.make_targets`.

    ``kind``:
      * "centerline": ``count`` poses at arc lengths ``linspace(s_start, s_end, count)``
        of the pipe's (smooth) centerline, x axis along the tangent, constant ``roll``
        about it (see the module docstring for roll 0; every roll in rad within
        [-2 pi, 2 pi], or in degrees as ``roll_deg`` / ``roll_start_deg`` /
        ``roll_end_deg``);
      * "roll_in_place": ``count`` poses all at arc length ``s_start``, the roll going
        ``roll_start -> roll_end -> roll_start`` linearly (a triangle in the waypoint
        index; with an odd count the middle waypoint is exactly ``roll_end``);
      * "poses": the explicit list ``poses`` of tool poses X_WT (Drake's transform
        schema, world frame);
      * "insertion": the tip's ``depths`` (m of the pipe's centerline from its mouth,
        in the order visited: increasing to insert, decreasing to retract) for an arm
        with a base feed, planned by follow-the-leader insertion
        (:func:`drake_snake.insert`) in ``mode``: "position" (the tip on the
        centerline, the default), "pointing" (and the tool along the tangent) or
        "pose" (and rolled by ``roll`` rad about it); the waypoints X_WT are the
        centerline frames at those depths (:meth:`drake_snake.insertion.SweptPath.frame`,
        rolled by ``roll`` in pose mode, else 0).
    """

    kind: str = "centerline"
    s_start: float = 0.0
    s_end: float = 0.0
    count: int = 50
    roll: float = 0.0
    roll_start: float = 0.0
    roll_end: float = 0.0
    poses: list[Transform] = field(default_factory=list)
    depths: list[float] = field(default_factory=list)
    mode: str = "position"


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=0.001)


def _default_visualization() -> VisualizationConfig:
    # 32 Hz (visualization.RECORDING_FPS); the recorded replay has one frame per publish
    return VisualizationConfig(publish_period=1.0 / 32.0)


@dataclass
class Scenario:
    """One run: arm, optional pipe, obstacles, targets, controller and timing, plus
    Drake's own configuration of the plant, the simulator and the visualization.

    ``name`` defaults to the file's stem when loaded from a file. ``directives`` add
    further models (Drake's ``ModelDirective``: ``add_model``, ``add_weld``, ...) to the
    plant; their collision geometry is an obstacle to the controller like any other.
    ``plant_config`` (``MultibodyPlantConfig``; its ``time_step`` > 0: the plant is
    discrete), ``simulator_config`` (``SimulatorConfig``; e.g.
    ``target_realtime_rate``) and ``visualization`` (``VisualizationConfig``, applied
    with ``ApplyVisualizationConfig``: illustration and proximity layers in Meshcat,
    each toggled in its menu) are Drake's.

    Timing: the target source holds the first waypoint for ``settle_time`` s, then
    spends ``segment_duration`` s on each following waypoint, so waypoint i is reached
    at :meth:`waypoint_times` ``[i] = settle_time + i * segment_duration`` and the run
    lasts :meth:`duration` s.
    """

    name: str = ""
    arm: ArmConfig = field(default_factory=ArmConfig)
    pipe: PipeConfig | None = None
    obstacles: list[ObstacleConfig] = field(default_factory=list)
    directives: list[ModelDirective] = field(default_factory=list)
    targets: TargetsConfig = field(default_factory=TargetsConfig)
    controller: ControllerParams = field(default_factory=ControllerParams)
    controller_period: float = 0.01
    segment_duration: float = 0.1
    settle_time: float = 0.5
    plant_config: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    simulator_config: SimulatorConfig = field(default_factory=SimulatorConfig)
    visualization: VisualizationConfig = field(default_factory=_default_visualization)

    @property
    def plant_time_step(self) -> float:
        """The plant's discrete time step, ``plant_config.time_step`` (s)."""
        return float(self.plant_config.time_step)

    # ------------------------------------------------------------------ builders
    def make_arm(self) -> SnakeArm | SerialChain:
        """The :class:`SnakeArm`, with X_WB from ``arm.X_WB``."""
        return self.arm.make_arm()

    def make_pipe_world(self) -> Pipe | None:
        """The :class:`Pipe` in the world frame W (for drawing), or None without a pipe."""
        return None if self.pipe is None else self.pipe.make_pipe_world()

    def make_pipe(self) -> Pipe | None:
        """The :class:`Pipe` in the arm's base frame B (what solve() takes), or None."""
        if self.pipe is None:
            return None
        X_BW = np.linalg.inv(self.arm.base_pose())
        pts = check_finite_array("pipe.centerline", self.pipe.centerline)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"pipe.centerline must have shape (k, 3), got {pts.shape}")
        pts_B = pts @ X_BW[:3, :3].T + X_BW[:3, 3]
        return Pipe(pts_B, self.pipe.radius, self.pipe.blend_radius)

    def make_targets(self) -> np.ndarray:
        """The tool waypoints X_WT in the world, (N, 4, 4)."""
        t = self.targets
        kind = t.kind
        if kind not in TARGET_KINDS:
            raise ValueError(f"targets.kind must be one of {TARGET_KINDS}, got {kind!r}")
        if kind == "insertion":
            return self._insertion_targets()
        count = _count("targets.count", t.count)
        if kind == "poses":
            if not t.poses:
                raise ValueError("targets.poses must be a non-empty list of poses X_WT")
            return np.array(
                [transform_matrix(f"targets.poses[{i}]", X) for i, X in enumerate(t.poses)]
            )
        pipe = self.make_pipe_world()
        if pipe is None:
            raise ValueError(
                f"targets.kind {kind!r} (the default is 'centerline') needs a pipe "
                f"(scenario {self.name!r}): give pipe: {{centerline: [...], radius: ...}}, "
                "or targets of kind 'poses'"
            )
        s_start = self._arc_length("targets.s_start", t.s_start, pipe)
        if kind == "centerline":
            s_end = self._arc_length("targets.s_end", t.s_end, pipe)
            s = np.linspace(s_start, s_end, count)
            roll = np.full(count, check_angle("targets.roll", t.roll, 2.0 * math.pi))
        else:
            r0 = check_angle("targets.roll_start", t.roll_start, 2.0 * math.pi)
            r1 = check_angle("targets.roll_end", t.roll_end, 2.0 * math.pi)
            u = np.linspace(0.0, 1.0, count)
            s = np.full(count, s_start)
            roll = r0 + (r1 - r0) * (1.0 - np.abs(2.0 * u - 1.0))
        R = transported_frames(pipe, s, self.arm.base_pose()[:3, 1])
        X = np.tile(np.eye(4), (count, 1, 1))
        for i in range(count):
            X[i, :3, 3] = pipe.point_at(s[i])[0]
            X[i, :3, :3] = R[i] @ rot_x(roll[i])
        return X

    def make_depths(self) -> np.ndarray:
        """The tip's depths (m) of an "insertion" scenario, (N,); ValueError otherwise."""
        if self.targets.kind != "insertion":
            raise ValueError(f"targets.kind must be 'insertion', got {self.targets.kind!r}")
        pipe = self.make_pipe()
        if pipe is None:
            raise ValueError(f"targets.kind 'insertion' needs a pipe (scenario {self.name!r})")
        if not self.make_arm().has_feed:
            raise ValueError("targets.kind 'insertion' needs an arm with arm.feed_range")
        d = check_finite_array("targets.depths", self.targets.depths)
        if d.ndim != 1 or d.size == 0:
            raise ValueError("targets.depths must be a non-empty list of depths (m)")
        if np.any(d < 0.0) or np.any(d > pipe.length):
            raise ValueError(
                f"targets.depths must lie in [0, {pipe.length:.6g}] m (the pipe's centerline)"
            )
        return d

    def insertion_mode(self) -> tuple[str, float]:
        """(mode, roll) of an "insertion" scenario's tool: ``targets.mode`` and, in pose
        mode, ``targets.roll`` (rad; 0 otherwise); ValueError naming a bad one."""
        from drake_snake.insertion import MODES as INSERTION_MODES

        mode = self.targets.mode
        if mode not in INSERTION_MODES:
            raise ValueError(f"targets.mode must be one of {INSERTION_MODES}, got {mode!r}")
        roll = _number("targets.roll", self.targets.roll)
        if roll != 0.0 and mode != "pose":
            raise ValueError(f"targets.roll is only used in pose mode, got mode {mode!r}")
        return mode, roll

    def _insertion_targets(self) -> np.ndarray:
        from drake_snake.insertion import SweptPath

        d = self.make_depths()
        _, roll = self.insertion_mode()
        path = SweptPath(typing.cast(Pipe, self.make_pipe()))  # SweptPath names a missing one
        X_WB = self.arm.base_pose()
        return np.array([X_WB @ path.frame(float(di), roll) for di in d])

    @staticmethod
    def _arc_length(name: str, value: Any, pipe: Pipe) -> float:
        s = _number(name, value)
        if not 0.0 <= s <= pipe.length:
            raise ValueError(f"{name} must lie in [0, {pipe.length:.6g}] (the pipe's length)")
        return s

    # ------------------------------------------------------------------ timing
    def waypoint_times(self) -> np.ndarray:
        """When the target source reaches each waypoint (s), (N,)."""
        n = self.make_targets().shape[0]
        self._check_timing()
        return self.settle_time + self.segment_duration * np.arange(n)

    def duration(self) -> float:
        """Total run time: ``settle_time + (N - 1) * segment_duration`` (s)."""
        return float(self.waypoint_times()[-1])

    def _check_timing(self) -> None:
        for name in ("controller_period", "segment_duration"):
            if not _number(name, getattr(self, name)) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not _number("plant_config.time_step", self.plant_config.time_step) > 0.0:
            raise ValueError(
                "plant_config.time_step must be positive (a discrete plant), "
                f"got {self.plant_config.time_step!r}"
            )
        if not _number("settle_time", self.settle_time) >= 0.0:
            raise ValueError(f"settle_time must be >= 0, got {self.settle_time!r}")
        rate = self.simulator_config.target_realtime_rate
        if not _number("simulator_config.target_realtime_rate", rate) >= 0.0:
            raise ValueError(f"simulator_config.target_realtime_rate must be >= 0, got {rate!r}")

    def validate(self) -> "Scenario":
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
def scenario_dir() -> Path:
    """The folder of the built-in scenario YAMLs (the repo's ``diagrams/``)."""
    return Path(diagrams_dir())


def builtin_scenario_names() -> list[str]:
    """Names of the built-in scenarios (the YAML files in :func:`scenario_dir`), sorted."""
    return sorted(p.stem for p in Path(scenario_dir()).glob("*.yaml"))


def load_scenario(path_or_name: "str | Path") -> Scenario:
    """A :class:`Scenario` from a YAML file, or a built-in one by bare name ("curved_pipe").

    Without a ``name:`` the scenario is named after the file's stem. A file shared with
    a HardwareStation (a top-level ``drake_snake:`` beside one station scenario, see the
    module docstring) gives the ``drake_snake`` part, the arm's pose from the station's
    weld, and the station's other models and configs. Unknown keys
    (named by their full path, e.g. ``arm.n_modulez``), mistyped values, and values
    that do not build (see :meth:`Scenario.validate`) are a ValueError.
    """
    import yaml  # type: ignore[import-untyped]  # PyYAML: pydrake parses YAML with it
    from pydrake.common.yaml import yaml_load, yaml_load_typed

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
        raw = yaml_load(filename=str(path))
    except (RuntimeError, yaml.YAMLError) as exc:
        raise ValueError(f"{path.name}: {exc}") from None
    if raw is None:
        raise ValueError(
            f"{path.name}: the file is empty; a scenario is a YAML mapping of Scenario "
            "fields (e.g. pipe:, targets:; see the built-in diagrams/curved_pipe.yaml)"
        )
    try:
        if isinstance(raw, dict) and SNAKE_KEY in raw:
            scenario = _load_station_file(path, raw)
        else:
            check_keys(raw, Scenario)
            # the keys are checked above; the typed load leaves the *_deg ones to _degrees
            scenario = yaml_load_typed(
                schema=Scenario,
                filename=str(path),
                defaults=Scenario(),
                allow_yaml_with_no_schema=True,
            )
            _degrees(raw, scenario)
    except (AssertionError, RuntimeError, TypeError, ValueError, yaml.YAMLError) as exc:
        raise ValueError(f"{path.name}: {exc}") from None
    if not scenario.name:
        scenario.name = path.stem
    try:
        return scenario.validate()
    except ValueError as exc:
        raise ValueError(f"{path.name}: {exc}") from None


@dataclass
class _StationPart:
    """What this package reads of a HardwareStation scenario (the rest is the station's)."""

    directives: list[ModelDirective] = field(default_factory=list)
    plant_config: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    simulator_config: SimulatorConfig = field(default_factory=SimulatorConfig)
    visualization: VisualizationConfig = field(default_factory=_default_visualization)


def station_file_parts(raw: Any) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """(station key, station part, drake_snake part) of a scenario file shared with a
    HardwareStation, from its untyped YAML data; ValueError when it is not one."""
    if not isinstance(raw, dict) or SNAKE_KEY not in raw:
        raise ValueError(f"a shared scenario file holds a top-level {SNAKE_KEY!r} key")
    others = [k for k in raw if k != SNAKE_KEY]
    if len(others) != 1:
        raise ValueError(
            f"beside {SNAKE_KEY!r} the file must hold exactly one HardwareStation scenario "
            f"(manipulation's LoadScenario format), got the keys {others}"
        )
    (key,) = others
    station, snake = raw[key], raw[SNAKE_KEY]
    for name, part in ((key, station), (SNAKE_KEY, snake)):
        if part is not None and not isinstance(part, dict):
            raise ValueError(f"{name} must be a mapping, got {part!r}")
    return key, station or {}, snake or {}


def _load_station_file(path: Path, raw: dict[str, Any]) -> Scenario:
    """The Scenario of a file shared with a HardwareStation (see the module docstring)."""
    from pydrake.common.yaml import yaml_load_typed

    key, station_raw, snake_raw = station_file_parts(raw)
    check_keys(snake_raw, Scenario, SNAKE_KEY)
    part_fields = _schema_fields(_StationPart) or {}
    for name, value in station_raw.items():
        if name in part_fields:
            check_keys(value, part_fields[name], f"{key}.{name}")
    scenario = Scenario()
    if snake_raw:
        scenario = yaml_load_typed(
            schema=Scenario, filename=str(path), child_name=SNAKE_KEY, defaults=Scenario()
        )
    part = _StationPart()
    if station_raw:
        part = yaml_load_typed(
            schema=_StationPart,
            filename=str(path),
            child_name=key,
            defaults=_StationPart(),
            allow_yaml_with_no_schema=True,  # model_drivers, cameras, ...: the station's
        )
    for name in _STATION_CONFIGS:
        if name in station_raw:
            if name in snake_raw:
                raise ValueError(
                    f"{name} is given in {key!r} and in {SNAKE_KEY!r}: give it once, in "
                    f"{key!r} (both worlds read it there)"
                )
            setattr(scenario, name, getattr(part, name))
    arm_at, weld_at = _station_arm_directives(key, part.directives)
    if "X_WB" in (snake_raw.get("arm") or {}):
        raise ValueError(
            f"{SNAKE_KEY}.arm.X_WB is given, but the arm's base pose is the weld "
            f"{key}.directives[{weld_at}]: drop one"
        )
    X_WB, station_arm = _station_arm(
        part.directives[arm_at], part.directives[weld_at], scenario.arm.link_radius
    )
    scenario.arm.X_WB = Transform(RigidTransform(X_WB))
    mine = _snake_arm(scenario, "a file shared with a HardwareStation")
    if mine.n_modules != station_arm.n_modules:
        diffs = [f"n_modules ({mine.n_modules} against {station_arm.n_modules})"]
    else:
        diffs = [
            what
            for what, ok in (
                ("link lengths", np.allclose(mine.link_lengths, station_arm.link_lengths)),
                (
                    "joint limits (wider than the model's)",
                    bool(
                        np.all(mine.q_upper <= station_arm.q_upper + 1e-9)
                        and np.all(mine.q_lower >= station_arm.q_lower - 1e-9)
                    ),
                ),
            )  # fmt: skip
            if not ok
        ]
    if diffs:
        raise ValueError(
            f"{SNAKE_KEY}.arm differs from the station's model "
            f"{part.directives[arm_at].add_model.file!r} in: {', '.join(diffs)}"
        )
    others = [d for i, d in enumerate(part.directives) if i not in (arm_at, weld_at)]
    scenario.directives = others + list(scenario.directives)
    return scenario


def _station_arm_directives(key: str, directives: list[ModelDirective]) -> tuple[int, int]:
    """Indices of the station's add_model of this package's arm and of its weld to the
    world; ValueError naming what is missing."""
    arms = [
        i
        for i, d in enumerate(directives)
        if d.add_model is not None and d.add_model.file.startswith("package://drake_snake/")
    ]
    if len(arms) != 1:
        raise ValueError(
            f"{key}.directives must add exactly one drake_snake arm "
            f"(add_model with file package://drake_snake/...), found {len(arms)}"
        )
    name = directives[arms[0]].add_model.name
    welds = [
        i
        for i, d in enumerate(directives)
        if d.add_weld is not None
        and d.add_weld.child == f"{name}::base"
        and d.add_weld.parent == "world"
    ]
    if len(welds) != 1:
        raise ValueError(
            f"{key}.directives must weld {name}::base to the world once (add_weld), "
            f"found {len(welds)}"
        )
    return arms[0], welds[0]


def _station_arm(
    add_model: ModelDirective, add_weld: ModelDirective, link_radius: float
) -> tuple[np.ndarray, SnakeArm]:
    """(X_WB, the SnakeArm) of the station's arm model, read from a plant of it."""
    from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.resources import add_package

    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    add_package(parser.package_map())
    ProcessModelDirectives(ModelDirectives(directives=[add_model, add_weld]), parser)
    plant.Finalize()
    instance = plant.GetModelInstanceByName(add_model.add_model.name)
    arm = SnakeArm.from_plant(plant, instance, link_radius=link_radius)
    return np.asarray(arm.X_WB, dtype=float), arm


# ---------------------------------------------------------------------- key check
#: The angle fields (rad, rad/s) that a scenario may give in degrees (deg, deg/s) as
#: ``<field>_deg``, per section.
DEGREE_FIELDS = {
    "arm": ("joint_limit",),
    "targets": ("roll", "roll_start", "roll_end"),
    "controller": ("tol_orientation", "max_joint_speed"),
}
_DEGREE_SCHEMAS = {ArmConfig: "arm", TargetsConfig: "targets", ControllerParams: "controller"}


def _degree_key(schema: Any, fields: dict[str, Any], key: str, value: dict) -> bool:
    """Whether ``key`` is the ``_deg`` form of an angle field of ``schema``; ValueError
    when the mapping ``value`` gives the field both ways."""
    base = key[: -len("_deg")] if key.endswith("_deg") else None
    section = _DEGREE_SCHEMAS.get(schema)
    if base is None or section is None or base not in DEGREE_FIELDS[section]:
        return False
    if base in value:
        raise ValueError(f"{section}.{base} and {section}.{key} given both: give one of them")
    return True


def _degrees(raw: Any, scenario: Scenario) -> None:
    """Set every angle field that ``raw`` (the untyped YAML) gives in degrees."""
    if not isinstance(raw, dict):
        return
    for section, names in DEGREE_FIELDS.items():
        given = raw.get(section)
        if not isinstance(given, dict):
            continue
        for name in names:
            if f"{name}_deg" in given:
                deg = _number(f"{section}.{name}_deg", given[f"{name}_deg"])
                setattr(getattr(scenario, section), name, math.radians(deg))


def _schema_fields(schema: Any) -> dict[str, Any] | None:
    """{field name: type} of a dataclass or a Drake config struct; None for others."""
    if dataclasses.is_dataclass(schema) and isinstance(schema, type):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    drake_fields = getattr(schema, "__fields__", None)
    if isinstance(drake_fields, tuple) and all(hasattr(f, "name") for f in drake_fields):
        return {f.name: f.type for f in drake_fields}
    return None


def _pick_variant(value: Any, schema: Any) -> Any:
    """The member of a Union (Optional, a tagged variant) that a YAML value selects."""
    if typing.get_origin(schema) is not typing.Union and not isinstance(schema, types.UnionType):
        return schema
    members = [m for m in typing.get_args(schema) if m is not type(None)]
    if isinstance(value, dict) and "_tag" in value:
        tag = str(value["_tag"]).lstrip("!")
        for m in members:
            if getattr(m, "__name__", None) == tag:
                return m
        return None
    return members[0] if len(members) == 1 or isinstance(value, dict) else None


def _vector_size(schema: Any) -> int | None:
    """N for a Drake schema field holding an N-vector (a Union with
    ``DeterministicVector`` of size N, the type of ``translation`` and ``deg``), else
    None."""
    if typing.get_origin(schema) is not typing.Union:
        return None
    for m in typing.get_args(schema):
        found = re.fullmatch(r"DeterministicVector\D(\d+)\D", getattr(m, "__name__", ""))
        if found:
            return int(found.group(1))
    return None


def check_keys(value: Any, schema: Any, path: str = "") -> None:
    """ValueError naming the full path (``arm.n_modulez``) of the first key in the
    untyped YAML data ``value`` that the schema has no field for.

    Walks dataclasses and Drake's config structs, lists, maps, Optionals and tagged
    variants (``!Rpy``); a string where a number is due is named too; values of other
    types are left to ``yaml_load_typed``.
    """
    size = _vector_size(schema)
    if size is not None and isinstance(value, list) and len(value) != size:
        raise ValueError(f"{path} must hold {size} numbers, got {len(value)}: {value!r}")
    schema = _pick_variant(value, schema)
    if schema is None or value is None:
        return
    origin = typing.get_origin(schema)
    if origin is list and isinstance(value, list):
        (item,) = typing.get_args(schema) or (None,)
        for i, v in enumerate(value):
            check_keys(v, item, f"{path}[{i}]")
        return
    if origin in (dict, collections.abc.Mapping) and isinstance(value, dict):
        args = typing.get_args(schema)
        for k, v in value.items():
            check_keys(v, args[1] if len(args) == 2 else None, f"{path}.{k}" if path else str(k))
        return
    fields = _schema_fields(schema)
    if fields is None:
        if schema in (int, float) and isinstance(value, str):
            try:
                schema(value)  # what yaml_load_typed will do with it ("1e-5" is a float)
            except ValueError:
                kind = "an integer" if schema is int else "a number"
                raise ValueError(f"{path} must be {kind}, got {value!r}") from None
        return
    if not isinstance(value, dict):
        name = getattr(schema, "__name__", str(schema))
        raise ValueError(f"{path or 'the file'} must be a mapping of {name} fields, got {value!r}")
    for key, v in value.items():
        if key == "_tag":
            continue
        where = f"{path}.{key}" if path else str(key)
        if key not in fields and _degree_key(schema, fields, key, value):
            if not _real(v) and not isinstance(v, str):
                raise ValueError(f"{where} must be a number (degrees), got {v!r}")
            continue
        if key not in fields:
            known = ", ".join(sorted(fields))
            raise ValueError(f"unknown key {where!r} (the keys there are: {known})")
        check_keys(v, fields[key], where)


# ---------------------------------------------------------------------- geometry helpers
_number = finite_scalar


def _count(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)
