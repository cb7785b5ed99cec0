"""The arm as a Drake model: SDFormat from a SnakeArm, and a SnakeArm from a plant (paper §2.1).

Module k is two revolute joints in series, ``yaw_k`` about z then ``pitch_k`` about
the new y, joined by a small ``cross_k`` body (the Hooke joint's cross), followed by
``link_k`` whose frame sits at the joint and whose body extends ``link_length[k]``
along its +x. The ``tool`` frame is at the tip of the last link. Joints, actuators
and the plant's positions all come in SnakeArm's q order.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike

from drake_snake.arm import SnakeArm
from drake_snake.resources import PACKAGE_NAME, add_package, models_dir

if TYPE_CHECKING:
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex, RigidBody
    from pydrake.systems.framework import Context

    from drake_snake.chain import SerialChain

__all__ = [
    "BASE_MASS",
    "CROSS_MASS",
    "FEED_JOINT",
    "LINK_DENSITY",
    "PAPER_MODEL_NAME",
    "PAPER_SDF_FILENAME",
    "PAPER_SDF_URL",
    "RAIL_BODY",
    "add_arm",
    "arm_differences",
    "arm_from_plant",
    "arm_sdf",
    "check_plant_instance",
    "joint_names",
    "link_names",
    "paper_sdf_path",
    "write_paper_sdf",
]

#: The paper gives no masses; links are solid cylinders of this density (kg/m^3,
#: roughly a printed-plastic module), enough for a plant that a PD controller can hold.
LINK_DENSITY = 1000.0
#: Mass (kg) of each Hooke cross between a module's yaw and pitch joints: small but
#: non-zero, so that the intermediate body has a valid, invertible inertia.
CROSS_MASS = 0.01
#: Base body mass (kg); it only matters when the base is left floating (weld=False).
BASE_MASS = 1.0

PAPER_SDF_FILENAME = "snake_arm.sdf"
PAPER_SDF_URL = f"package://{PACKAGE_NAME}/{PAPER_SDF_FILENAME}"
PAPER_MODEL_NAME = "snake_arm"

#: Alternating link colours (RGBA) so that the modules read apart in Meshcat.
_COLOURS = ("0.93 0.55 0.13 1", "0.18 0.29 0.45 1")
_GROUP = "arm_self"


def _f(x: float) -> str:
    """Shortest exact text of a float, so the generated file is reproducible bit for bit."""
    return repr(float(x))


def joint_names(arm: SnakeArm) -> list[str]:
    """Joint names in SnakeArm's q order: yaw_0, pitch_0, yaw_1, ... (without the feed)."""
    _check_arm(arm)
    return [f"{axis}_{k}" for k in range(arm.n_modules) for axis in ("yaw", "pitch")]


#: The prismatic joint of an arm with a base feed, and the body it slides on.
FEED_JOINT = "feed"
RAIL_BODY = "rail"


def link_names(arm: SnakeArm) -> list[str]:
    """Names of the link bodies, base to tip."""
    _check_arm(arm)
    return [f"link_{k}" for k in range(arm.n_modules)]


def _check_arm(arm: Any) -> None:
    if not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")


def _check_model_name(argument: str, name: Any) -> None:
    if not isinstance(name, str) or not name or any(c in name for c in "<>&\"'"):
        raise ValueError(f"{argument} must be a non-empty XML-safe string, got {name!r}")
    if "::" in name:
        raise ValueError(f"{argument} must not contain '::' (Drake's scope separator): {name!r}")


def _inertia_block(
    mass: float, ixx: float, iyy: float, izz: float, com_x: float, indent: int
) -> list[str]:
    pad = " " * indent
    return [
        f"{pad}<inertial>",
        f"{pad}  <pose>{_f(com_x)} 0 0 0 0 0</pose>",
        f"{pad}  <mass>{_f(mass)}</mass>",
        f"{pad}  <inertia>",
        f"{pad}    <ixx>{_f(ixx)}</ixx>",
        f"{pad}    <iyy>{_f(iyy)}</iyy>",
        f"{pad}    <izz>{_f(izz)}</izz>",
        f"{pad}    <ixy>0</ixy>",
        f"{pad}    <ixz>0</ixz>",
        f"{pad}    <iyz>0</iyz>",
        f"{pad}  </inertia>",
        f"{pad}</inertial>",
    ]


def _capsule(
    tag: str, name: str, length: float, radius: float, colour: str | None = None
) -> list[str]:
    # an SDF capsule's axis is its z; pitch by pi/2 lays it along the link's +x, from
    # the joint (x = 0) to the next joint (x = length): the same swept segment of
    # radius link_radius that the solvers and Obstacles use
    lines = [
        f'      <{tag} name="{name}">',
        f"        <pose>{_f(0.5 * length)} 0 0 0 {_f(math.pi / 2)} 0</pose>",
        "        <geometry>",
        f"          <capsule><radius>{_f(radius)}</radius><length>{_f(length)}</length></capsule>",
        "        </geometry>",
    ]
    if colour is not None:
        lines += [
            f"        <material><diffuse>{colour}</diffuse><ambient>{colour}</ambient></material>"
        ]
    lines.append(f"      </{tag}>")
    return lines


def _joint(
    name: str,
    parent: str,
    child: str,
    axis: str,
    lower: float,
    upper: float,
    kind: str = "revolute",
) -> list[str]:
    return [
        f'    <joint name="{name}" type="{kind}">',
        f"      <parent>{parent}</parent>",
        f"      <child>{child}</child>",
        "      <axis>",
        f"        <xyz>{axis}</xyz>",
        f"        <limit><lower>{_f(lower)}</lower><upper>{_f(upper)}</upper></limit>",
        "      </axis>",
        "    </joint>",
    ]


def arm_sdf(arm: SnakeArm, name: str = PAPER_MODEL_NAME) -> str:
    """SDFormat 1.9 text of ``arm``: bodies ``base``, ``cross_k``, ``link_k``; frame ``tool``.

    Every revolute joint gets a Drake actuator (the parser adds one per joint whose
    effort limit is not zero, and SDF's default is unlimited). The links' collision
    capsules are filtered against each other (group ``arm_self``). ``arm.X_WB`` is
    not part of the model: :func:`add_arm` welds ``base`` there. An arm with a base
    feed gets a ``rail`` body (at B) and a prismatic joint ``feed`` along its x axis,
    limited to ``arm.feed_range``, that carries ``base``; the plant's positions are
    then the feed followed by q, and :func:`add_arm` welds ``rail`` at ``arm.X_WB``.
    """
    _check_arm(arm)
    _check_model_name("name", name)
    n = arm.n_modules
    a = arm.link_lengths
    r = arm.link_radii
    lo, hi = arm.q_lower, arm.q_upper
    out = [
        '<?xml version="1.0"?>',
        "<!-- Generated by drake_snake.model.arm_sdf; do not edit by hand. -->",
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">',
        f'  <model name="{name}">',
    ]
    # a thin disc of the first link's radius: a valid inertia should the base float
    rb = float(r[0])
    disc = (BASE_MASS * rb**2 / 4, BASE_MASS * rb**2 / 4, BASE_MASS * rb**2 / 2)
    if arm.has_feed:
        lo_f, hi_f = cast("tuple[float, float]", arm.feed_range)
        out.append(f'    <link name="{RAIL_BODY}">')
        out += _inertia_block(BASE_MASS, *disc, 0.0, 6)
        out.append("    </link>")
    out.append('    <link name="base">')
    out += _inertia_block(BASE_MASS, *disc, 0.0, 6)
    out.append("    </link>")
    if arm.has_feed:
        out += _joint(FEED_JOINT, RAIL_BODY, "base", "1 0 0", lo_f, hi_f, kind="prismatic")
    for k in range(n):
        parent = "base" if k == 0 else f"link_{k - 1}"
        x_parent = 0.0 if k == 0 else float(a[k - 1])
        # the cross is a small sphere-like body at the joint point
        i_cross = 0.4 * CROSS_MASS * (0.5 * float(r[k])) ** 2
        out.append(f'    <link name="cross_{k}">')
        out.append(f'      <pose relative_to="{parent}">{_f(x_parent)} 0 0 0 0 0</pose>')
        out += _inertia_block(CROSS_MASS, i_cross, i_cross, i_cross, 0.0, 6)
        out.append("    </link>")
        out += _joint(f"yaw_{k}", parent, f"cross_{k}", "0 0 1", lo[2 * k], hi[2 * k])
        # link_k: a solid cylinder along +x from the joint, centre of mass half way
        L, rk = float(a[k]), float(r[k])
        m = LINK_DENSITY * math.pi * rk**2 * L
        i_axial = 0.5 * m * rk**2
        i_trans = m * (3.0 * rk**2 + L**2) / 12.0
        out.append(f'    <link name="link_{k}">')
        out.append(f'      <pose relative_to="cross_{k}">0 0 0 0 0 0</pose>')
        out += _inertia_block(m, i_axial, i_trans, i_trans, 0.5 * L, 6)
        out += _capsule("collision", "collision", L, rk)
        out += _capsule("visual", "visual", L, rk, _COLOURS[k % 2])
        out.append("    </link>")
        out += _joint(
            f"pitch_{k}", f"cross_{k}", f"link_{k}", "0 1 0", lo[2 * k + 1], hi[2 * k + 1]
        )
    out += [
        f'    <frame name="tool" attached_to="link_{n - 1}">',
        f"      <pose>{_f(a[n - 1])} 0 0 0 0 0</pose>",
        "    </frame>",
        f'    <drake:collision_filter_group name="{_GROUP}">',
    ]
    out += [f"      <drake:member>link_{k}</drake:member>" for k in range(n)]
    out += [
        f"      <drake:ignored_collision_filter_group>{_GROUP}"
        "</drake:ignored_collision_filter_group>",
        "    </drake:collision_filter_group>",
        "  </model>",
        "</sdf>",
        "",
    ]
    return "\n".join(out)


def paper_sdf_path() -> Path:
    """The committed SDF of the paper arm (models/snake_arm.sdf)."""
    return models_dir() / PAPER_SDF_FILENAME


def write_paper_sdf(path: str | Path | None = None) -> Path:
    """Regenerate models/snake_arm.sdf from ``SnakeArm.paper()``; returns the path written."""
    path = paper_sdf_path() if path is None else Path(path)
    path.write_text(arm_sdf(SnakeArm.paper()), encoding="utf-8")
    return path


def add_arm(
    plant: MultibodyPlant,
    arm: SnakeArm | None = None,
    model_name: str = PAPER_MODEL_NAME,
    weld: bool = True,
) -> ModelInstanceIndex:
    """Add ``arm`` (default: the paper's) to a MultibodyPlant; returns its ModelInstanceIndex.

    The paper arm loads from ``package://drake_snake/snake_arm.sdf`` (the package is
    registered with the parser's PackageMap); any other arm, or another model name,
    from the generated string. With ``weld=True`` the ``base`` frame is welded to the
    world at ``arm.X_WB`` (for an arm with a feed, the ``rail`` the base slides on);
    otherwise it floats.
    """
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser

    if arm is None:
        arm = SnakeArm.paper()
    _check_arm(arm)
    _check_model_name("model_name", model_name)
    if plant.is_finalized():
        # Drake aborts the process on adding a model to a finalized plant
        raise ValueError("plant is finalized: add the arm before plant.Finalize()")
    sdf = arm_sdf(arm, model_name)
    parser = Parser(plant)
    if sdf == arm_sdf(SnakeArm.paper(), PAPER_MODEL_NAME):
        add_package(parser.package_map())
        (instance,) = parser.AddModels(url=PAPER_SDF_URL)
    else:
        (instance,) = parser.AddModelsFromString(sdf, "sdf")
    if weld:
        plant.WeldFrames(
            plant.world_frame(),
            plant.GetFrameByName(RAIL_BODY if arm.has_feed else "base", instance),
            RigidTransform(np.asarray(arm.X_WB)),
        )
    return instance


#: Tolerance (m, rad) of the check that a plant's arm follows SnakeArm's kinematics.
FROM_PLANT_TOL = 1e-9


def _link_radius_from_geometry(
    plant: MultibodyPlant, body: RigidBody, scene_graph: SceneGraph
) -> float:
    from pydrake.geometry import Capsule, Cylinder, Sphere

    inspector = scene_graph.model_inspector()
    radii = []
    for gid in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(gid)
        if isinstance(shape, (Capsule, Cylinder, Sphere)):
            radii.append(shape.radius())
    if not radii:
        raise ValueError(
            f"body {body.name()!r} has no capsule, cylinder or sphere collision geometry to "
            "read its radius from; pass link_radius"
        )
    return max(radii)


def check_plant_instance(plant: Any, model_instance: Any) -> None:
    """ValueError unless ``plant`` is a finalized MultibodyPlant and ``model_instance`` a
    ModelInstanceIndex of it."""
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import ModelInstanceIndex

    if not isinstance(plant, MultibodyPlant):
        raise ValueError(f"plant must be a MultibodyPlant, got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError("plant must be finalized")
    if not isinstance(model_instance, ModelInstanceIndex):
        raise ValueError(
            f"model_instance must be a ModelInstanceIndex, got {type(model_instance).__name__}"
        )
    if int(model_instance) >= plant.num_model_instances():
        raise ValueError(f"model_instance {model_instance} is not in the plant")


def arm_from_plant(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    link_radius: ArrayLike | None = None,
    scene_graph: SceneGraph | None = None,
    tool_frame: str = "tool",
) -> SnakeArm:
    """The :class:`SnakeArm` of ``model_instance`` in a finalized MultibodyPlant.

    Reads the joints in the plant's position order (revolute joints, two per module,
    a serial chain), the joint points and axes at q = 0 with the base where the weld
    puts it (or, for a floating base, where the default context has it), the tool
    frame ``tool_frame`` for the last link's length, and the joints' position limits.
    The link radii are ``link_radius`` (scalar or per link), or read from the link
    bodies' capsule/cylinder collision geometry through ``scene_graph``.

    A prismatic joint named ``feed`` (:data:`FEED_JOINT`) that carries the first
    module's parent body is the arm's base feed: its position limits are the arm's
    ``feed_range`` and X_WB is the base at zero feed (for :func:`add_arm`'s model, the
    weld of the ``rail``). The kinematics check below includes random feeds, so a
    feed that does not slide along the base's x axis is a ValueError.

    The result is checked against the plant: its forward kinematics must reproduce the
    plant's tool pose at q = 0 and at two other configurations within
    :data:`FROM_PLANT_TOL`. Anything that does not follow SnakeArm's kinematics (yaw
    about z, then pitch about the new y, links along x) is a ValueError saying what.

    A model that is not a SnakeArm is a ValueError that says what differs and that
    :func:`read_arm` / :func:`chain_from_plant` read any serial chain.
    """
    try:
        return _snake_arm_from_plant(plant, model_instance, link_radius, scene_graph, tool_frame)
    except ValueError as exc:
        text = str(exc)
        if "MultibodyPlant" in text or "ModelInstanceIndex" in text or "finalized" in text:
            raise
        raise ValueError(
            f"{text} (a snake robot of another convention is a SerialChain: "
            "drake_snake.read_arm(plant, model_instance, ...) reads any serial chain)"
        ) from None


def _snake_arm_from_plant(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    link_radius: ArrayLike | None,
    scene_graph: SceneGraph | None,
    tool_frame: str,
) -> SnakeArm:
    """The SnakeArm reading itself (see :func:`arm_from_plant`)."""
    check_plant_instance(plant, model_instance)
    if not plant.HasModelInstanceNamed(plant.GetModelInstanceName(model_instance)):
        raise ValueError(f"model_instance {model_instance} is not in the plant")
    joints, feed = _snake_joints(plant, model_instance)
    nq = len(joints)
    if not plant.HasFrameNamed(tool_frame, model_instance):
        raise ValueError(f"the model instance has no frame {tool_frame!r} (the tool)")
    tool = plant.GetFrameByName(tool_frame, model_instance)
    if tool.body().index() != joints[-1].child_body().index():
        raise ValueError(f"frame {tool_frame!r} is not on the last joint's child body")

    feed_range = None
    if feed is not None:
        feed_range = _feed_range_of(plant, feed, joints[0])
    ctx = plant.CreateDefaultContext()
    for joint in joints:
        joint.set_angle(ctx, 0.0)
    if feed is not None:
        feed.set_translation(ctx, 0.0)
    world = plant.world_frame()

    def pose(frame: Frame) -> np.ndarray:
        return plant.CalcRelativeTransform(ctx, world, frame).GetAsMatrix4()

    lengths, X_WB = _snake_lengths_and_base(joints, pose, tool)
    lower, upper = _revolute_limits(joints)
    if link_radius is None:
        if scene_graph is None:
            raise ValueError("link_radius is needed (or scene_graph, to read it from the links)")
        link_radius = [
            _link_radius_from_geometry(plant, j.child_body(), scene_graph) for j in joints[1::2]
        ]
    try:
        arm = SnakeArm(
            nq // 2, lengths, link_radius, lower, upper, X_WB=X_WB, feed_range=feed_range
        )
    except ValueError as exc:
        raise ValueError(f"the plant's arm does not make a SnakeArm: {exc}") from None
    _check_snake_fk(arm, joints, feed, feed_range, ctx, pose, tool)
    return arm


def _snake_joints(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex
) -> tuple[list[Joint], Joint | None]:
    """The arm's revolute joints in position order (a serial chain, 2 per module) and its feed."""
    from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint

    joints = []
    feed = None
    for j in plant.GetJointIndices(model_instance):
        joint = plant.get_joint(j)
        if joint.num_positions() == 0:
            continue
        if joint.parent_body().index() == plant.world_body().index() and joint.num_positions() > 1:
            continue  # a floating base: its pose comes from the default context
        if isinstance(joint, PrismaticJoint) and joint.name() == FEED_JOINT and feed is None:
            feed = joint
            continue
        if not isinstance(joint, RevoluteJoint):
            raise ValueError(
                f"joint {joint.name()!r} is a {joint.type_name()} joint; a snake arm has "
                "revolute joints only"
            )
        joints.append(joint)
    joints.sort(key=lambda jt: jt.position_start())
    nq = len(joints)
    if nq == 0 or nq % 2:
        raise ValueError(
            f"the model instance has {nq} revolute joints; a snake arm has 2 per module"
        )
    for prev, nxt in zip(joints[:-1], joints[1:], strict=True):
        if nxt.parent_body().index() != prev.child_body().index():
            raise ValueError(
                f"joint {nxt.name()!r} does not follow {prev.name()!r} in a serial chain"
            )
    return joints, feed


def _snake_lengths_and_base(
    joints: list[Joint], pose: Callable[[Frame], np.ndarray], tool: Frame
) -> tuple[np.ndarray, np.ndarray]:
    """The link lengths and X_WB of the snake arm at q = 0; a module's joints share a point."""
    points, axes = [], []
    for joint in joints:
        X_WF = pose(joint.frame_on_parent())
        points.append(X_WF[:3, 3])
        axes.append(X_WF[:3, :3] @ np.asarray(joint.revolute_axis()))
    n = len(joints) // 2
    p_tool = pose(tool)[:3, 3]
    P = [points[2 * k] for k in range(n)] + [p_tool]
    for k in range(n):
        gap = float(np.linalg.norm(points[2 * k + 1] - points[2 * k]))
        if gap > FROM_PLANT_TOL:
            raise ValueError(
                f"joints {joints[2 * k].name()!r} and {joints[2 * k + 1].name()!r} are "
                f"{gap:.3g} m apart; a module's two joints share one point"
            )
    lengths = np.array([np.linalg.norm(P[k + 1] - P[k]) for k in range(n)])
    z = axes[0] / np.linalg.norm(axes[0])
    x = (P[1] - P[0]) / lengths[0]
    X_WB = np.eye(4)
    X_WB[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    X_WB[:3, 3] = P[0]
    return lengths, X_WB


def _revolute_limits(joints: list[Joint]) -> tuple[np.ndarray, np.ndarray]:
    """The joints' (lower, upper) position limits; ValueError naming one that is not finite."""
    lower = np.array([joint.position_lower_limits()[0] for joint in joints])
    upper = np.array([joint.position_upper_limits()[0] for joint in joints])
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        bad = joints[int(np.argmin(np.isfinite(lower) & np.isfinite(upper)))].name()
        raise ValueError(f"joint {bad!r} has no finite position limits")
    return lower, upper


def _check_snake_fk(
    arm: SnakeArm,
    joints: list[Joint],
    feed: Joint | None,
    feed_range: tuple[float, float] | None,
    ctx: Context,
    pose: Callable[[Frame], np.ndarray],
    tool: Frame,
) -> None:
    """The plant's tool against the arm's forward kinematics at q = 0 and two random (q, feed)."""
    rng = np.random.default_rng(0)
    for trial in range(3):
        q = np.zeros(len(joints)) if trial == 0 else rng.uniform(arm.q_lower, arm.q_upper)
        for joint, qi in zip(joints, q, strict=True):
            joint.set_angle(ctx, qi)
        f = 0.0
        if feed is not None and trial > 0:
            f = float(rng.uniform(*cast("tuple[float, float]", feed_range)))
            feed.set_translation(ctx, f)
        X_plant = pose(tool)
        X_arm = arm.X_WB @ arm.fk(q, feed=f)
        dp = float(np.linalg.norm(X_plant[:3, 3] - X_arm[:3, 3]))
        dR = float(np.max(np.abs(X_plant[:3, :3] - X_arm[:3, :3])))
        if dp > FROM_PLANT_TOL * max(1.0, arm.length) or dR > FROM_PLANT_TOL * 10:
            raise ValueError(
                "the plant's kinematics do not follow SnakeArm's (yaw about z, then pitch "
                f"about the new y, links along x, the feed along the base's x): at feed "
                f"{f:.4g} m, q = {np.round(q, 4).tolist()} the "
                f"plant's tool is {dp:.3g} m / {dR:.3g} (rotation entries) from the arm's"
            )


def _feed_range_of(plant: MultibodyPlant, feed: Joint, first: Joint) -> tuple[float, float]:
    """(lo, hi) of the feed joint; ValueError unless it carries the first module."""
    if feed.child_body().index() != first.parent_body().index():
        raise ValueError(
            f"joint {FEED_JOINT!r} must carry the body of joint {first.name()!r} (the base)"
        )
    lo = float(feed.position_lower_limits()[0])
    hi = float(feed.position_upper_limits()[0])
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"joint {FEED_JOINT!r} has no finite position limits")
    return (lo, hi)


def arm_differences(arm: SnakeArm, plant_arm: SnakeArm, tol: float = FROM_PLANT_TOL) -> list[str]:
    """What differs between ``arm`` and the arm read from a plant (:func:`arm_from_plant`):
    a list of sentences, empty when the arm's kinematics are the plant's and its joint
    limits lie within the plant's."""
    out = []
    if arm.nq != plant_arm.nq:
        return [f"nq: the arm has {arm.nq} joints, the plant {plant_arm.nq}"]
    dp = float(np.linalg.norm(arm.X_WB[:3, 3] - plant_arm.X_WB[:3, 3]))
    # the angle from the chord |Ra - Rb|_F = 2 sqrt(2) sin(angle / 2), well-conditioned
    # near 0 (acos of the trace turns a round-off of 1e-16 into 2e-8 rad)
    chord = float(np.linalg.norm(arm.X_WB[:3, :3] - plant_arm.X_WB[:3, :3]))
    angle = 2.0 * math.asin(min(1.0, chord / (2.0 * math.sqrt(2.0))))
    if dp > tol or angle > tol:
        out.append(
            f"X_WB: the arm's base is {dp * 1e3:.4g} mm and {math.degrees(angle):.4g} deg "
            "from the plant's"
        )
    da = np.abs(arm.link_lengths - plant_arm.link_lengths)
    if np.any(da > tol):
        k = int(np.argmax(da))
        out.append(
            f"link_lengths[{k}]: the arm's is {arm.link_lengths[k]:.6g} m, the plant's "
            f"{plant_arm.link_lengths[k]:.6g} m"
        )
    if arm.has_feed != plant_arm.has_feed:
        if arm.has_feed:
            out.append("feed_range: the arm has a base feed, the plant's arm has none")
        else:
            out.append("feed_range: the arm has no base feed, the plant's arm has one")
    elif arm.has_feed:
        lo, hi = cast("tuple[float, float]", arm.feed_range)
        plo, phi = cast("tuple[float, float]", plant_arm.feed_range)
        if plo - lo > tol or hi - phi > tol:
            out.append(
                f"feed_range: the arm allows [{lo:.6g}, {hi:.6g}] m, the plant "
                f"[{plo:.6g}, {phi:.6g}] m"
            )
    below = plant_arm.q_lower - arm.q_lower
    above = arm.q_upper - plant_arm.q_upper
    if np.any(below > tol) or np.any(above > tol):
        i = int(np.argmax(np.maximum(below, above)))
        out.append(
            f"joint limits of q[{i}]: the arm allows [{arm.q_lower[i]:.6g}, {arm.q_upper[i]:.6g}] "
            f"rad, the plant [{plant_arm.q_lower[i]:.6g}, {plant_arm.q_upper[i]:.6g}] rad"
        )
    return out


# ---------------------------------------------------------------------- any serial chain
#: Tolerance (m, and rotation-matrix entries) of the check that a chain read from a plant
#: reproduces the plant's forward kinematics (it is exact up to round-off: the chain
#: holds the plant's own transforms)
CHAIN_FK_TOL = 1e-10


def _joint_kind(joint: Joint) -> str:
    """'revolute', 'universal', 'prismatic', 'weld', or the joint's own type name."""
    from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, UniversalJoint, WeldJoint

    if isinstance(joint, RevoluteJoint):
        return "revolute"
    if isinstance(joint, UniversalJoint):
        return "universal"
    if isinstance(joint, PrismaticJoint):
        return "prismatic"
    if isinstance(joint, WeldJoint):
        return "weld"
    return joint.type_name()


def _inboard_joints(plant: MultibodyPlant, model_instance: ModelInstanceIndex) -> dict[int, Joint]:
    """body index -> the joint whose child it is, over every joint of the plant."""
    from pydrake.multibody.tree import JointIndex

    inboard = {}
    for j in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(j))
        inboard[int(joint.child_body().index())] = joint
    return inboard


def _path_to_root(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex, body: RigidBody
) -> list[Joint]:
    """The joints from the root (a world weld, or a floating base) down to ``body``,
    root first."""
    inboard = _inboard_joints(plant, model_instance)
    world = int(plant.world_body().index())
    path = []
    b = int(body.index())
    while b != world and b in inboard:
        joint = inboard[b]
        path.append(joint)
        b = int(joint.parent_body().index())
    path.reverse()
    return path


def _tool_of(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    tool_frame: str | None,
    moving: list[Joint],
) -> Frame:
    """The tool frame by name; without one, the body frame of the chain's tip body: the
    child of the last moving joint, or the one body welded below it at the far end."""
    if tool_frame is not None and plant.HasFrameNamed(tool_frame, model_instance):
        return plant.GetFrameByName(tool_frame, model_instance)
    if tool_frame is not None and tool_frame != "tool":
        raise ValueError(
            f"the model instance has no frame {tool_frame!r} (the tool); name one of its "
            "frames with tool_frame=, or pass tool_frame=None for the chain's tip body"
        )
    from pydrake.multibody.tree import WeldJoint

    # follow welds down from the last moving joint's child while they do not branch
    body = moving[-1].child_body()
    while True:
        below = [
            plant.get_joint(j)
            for j in plant.GetJointIndices(model_instance)
            if plant.get_joint(j).parent_body().index() == body.index()
        ]
        if len(below) != 1 or not isinstance(below[0], WeldJoint):
            break
        body = below[0].child_body()
    return body.body_frame()


def _check_no_loops(plant: MultibodyPlant, allow_constraints: bool) -> None:
    """ValueError when the plant holds constraints (ball, distance, weld, coupler) and
    the caller has not said that none of them closes a loop through the arm (pydrake
    does not tell which bodies a constraint joins)."""
    n = plant.num_constraints()
    if n and not allow_constraints:
        raise ValueError(
            f"the plant holds {n} constraint(s) (ball, distance, weld or coupler); one that "
            "joins the arm's bodies closes a kinematic loop, and a snake arm is an open "
            "serial chain; pass allow_constraints=True if none of them involves the arm"
        )


def _collision_radius(
    plant: MultibodyPlant, bodies: list[RigidBody], scene_graph: SceneGraph
) -> float | None:
    """The largest radius of the capsule, cylinder or sphere collision shapes of the
    bodies (a box: half its smallest side); None when they have none."""
    from pydrake.geometry import Box, Capsule, Cylinder, Sphere

    inspector = scene_graph.model_inspector()
    radii = []
    for body in bodies:
        for gid in plant.GetCollisionGeometriesForBody(body):
            shape = inspector.GetShape(gid)
            if isinstance(shape, (Capsule, Cylinder, Sphere)):
                radii.append(shape.radius())
            elif isinstance(shape, Box):
                radii.append(0.5 * min(shape.width(), shape.depth(), shape.height()))
    return max(radii) if radii else None


def chain_from_plant(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    link_radius: ArrayLike | None = None,
    scene_graph: SceneGraph | None = None,
    tool_frame: str | None = "tool",
    feed_joint: str = FEED_JOINT,
    pointing_axis: ArrayLike | None = None,
    default_limits: ArrayLike | None = None,
    allow_constraints: bool = False,
) -> SerialChain:
    """The :class:`drake_snake.SerialChain` of ``model_instance`` in a finalized plant.

    The chain is the path of joints from the instance's root (welded to the world, or
    floating: then its pose comes from the default context) down to the tool frame
    ``tool_frame`` (default ``tool``; when the instance has no frame of that name and
    the name is the default, or for None, the body frame of the chain's tip body: the
    last moving joint's child, followed down through welds while they do not branch).
    Revolute joints are one joint each, universal joints two (their two axes at one
    point), welded bodies fold into the fixed transforms; a prismatic joint named
    ``feed_joint`` above the first revolute joint is the base feed (the base frame B
    then has its x axis along the feed). Every transform is the plant's own, read at
    q = 0, so the chain's FK is the plant's to round-off (checked at random q).

    ``pointing_axis``: the tool's pointing direction in its frame; None picks the
    signed tool axis nearest the direction from the last joint's origin to the tool
    (x when the tool sits on the last axis). Link radii: ``link_radius`` (scalar, or
    one per segment), else the collision shapes of each segment's bodies through
    ``scene_graph`` (a segment whose bodies have none takes its nearest neighbour's).
    Joint limits are the plant's; ``default_limits=(lower, upper)`` (rad) serves the
    joints that have none in the plant (Drake's SDFormat parser keeps none for a
    universal joint).

    A model this cannot serve is a ValueError naming the joint and the feature: a
    branching tree, a prismatic joint inside the chain (or a base slide not named
    ``feed_joint``), a ball or other multi-axis joint, a joint without finite position
    limits, a closed loop (any constraint in the plant, unless ``allow_constraints``
    says none joins the arm), positions not in chain order.
    """
    from drake_snake.chain import SerialChain

    check_plant_instance(plant, model_instance)
    _check_no_loops(plant, allow_constraints)
    tool, path = _tool_and_path(plant, model_instance, tool_frame)
    chain, feed = _chain_joints(plant, path, feed_joint)
    limits = _chain_limits(chain, feed, default_limits)
    _check_chain_order(chain, feed)
    return _chain_from_joints(
        plant, model_instance, chain, feed, tool, link_radius, scene_graph, pointing_axis,
        limits, SerialChain,
    )  # fmt: skip


def _tool_and_path(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex, tool_frame: str | None
) -> tuple[Frame, list[Joint]]:
    """The tool frame and the joints from it to the root; ValueError for a branching tree."""
    all_moving = [
        plant.get_joint(j)
        for j in plant.GetJointIndices(model_instance)
        if plant.get_joint(j).num_positions() > 0
    ]
    if not any(_joint_kind(j) in ("revolute", "universal") for j in all_moving):
        raise ValueError("the model instance has no revolute or universal joint: no arm to read")
    # the tip: the deepest revolute/universal joint's path must contain every other one
    candidates = [j for j in all_moving if _joint_kind(j) in ("revolute", "universal")]
    paths = {int(j.index()): _path_to_root(plant, model_instance, j.child_body())
             for j in candidates}  # fmt: skip
    tip = max(candidates, key=lambda j: len(paths[int(j.index())]))
    provisional = [j for j in paths[int(tip.index())] if j.num_positions() > 0]
    tool = _tool_of(plant, model_instance, tool_frame, provisional)
    path = _path_to_root(plant, model_instance, tool.body())
    on_path = {int(j.index()) for j in path}
    for joint in all_moving:
        if int(joint.index()) not in on_path:
            raise ValueError(
                f"joint {joint.name()!r} is not on the path from the base to the tool frame "
                f"{tool.name()!r}: the model is a branching tree, and a snake arm is a serial "
                "chain (weld or remove the branch, or name the right tool_frame)"
            )
    return tool, path


def _chain_joints(
    plant: MultibodyPlant, path: list[Joint], feed_joint: str
) -> tuple[list[Joint], Joint | None]:
    """The revolute/universal joints of ``path`` and its base feed, refusing other joints."""
    feed = None
    chain: list = []
    for joint in path:
        kind = _joint_kind(joint)
        if joint.num_positions() == 0:
            continue
        if joint.parent_body().index() == plant.world_body().index() and kind not in (
            "revolute", "universal", "prismatic"
        ):  # fmt: skip
            continue  # a floating base: its pose comes from the default context
        if kind == "prismatic":
            if chain:
                raise ValueError(
                    f"joint {joint.name()!r} is a prismatic joint inside the chain; only a "
                    "base feed (above the first revolute joint) may slide"
                )
            if joint.name() != feed_joint:
                raise ValueError(
                    f"joint {joint.name()!r} is a prismatic joint at the base; to use it as "
                    f"the base feed pass feed_joint={joint.name()!r}"
                )
            if feed is not None:
                raise ValueError(f"joint {joint.name()!r} is a second base slide")
            feed = joint
            continue
        if kind not in ("revolute", "universal"):
            raise ValueError(
                f"joint {joint.name()!r} is a {joint.type_name()} joint; a snake arm's joints "
                "are revolute or universal (split it into revolute joints)"
            )
        chain.append(joint)
    return chain, feed


def _chain_limits(
    chain: list[Joint], feed: Joint | None, default_limits: ArrayLike | None
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """(lower, upper) per joint index, ``default_limits`` for the joints the plant has none."""
    limits = {}
    if default_limits is not None:
        from drake_snake.validation import check_finite_array

        pair = check_finite_array("default_limits", default_limits, (2,))
        if not pair[0] < pair[1]:
            raise ValueError(
                f"default_limits must be (lower, upper) with lower < upper, got {pair}"
            )
    for joint in chain + ([feed] if feed is not None else []):
        lo = np.array(joint.position_lower_limits(), float)
        hi = np.array(joint.position_upper_limits(), float)
        missing = ~(np.isfinite(lo) & np.isfinite(hi))
        if np.any(missing) and (default_limits is None or joint is feed):
            fix = (
                "give it <limit> lower and upper values in the model"
                if joint is feed or _joint_kind(joint) != "universal"
                else "Drake's SDFormat parser keeps no limits for a universal joint: pass "
                "default_limits=(lower, upper) in rad, or set them with "
                "joint.set_position_limits() before Finalize()"
            )
            raise ValueError(f"joint {joint.name()!r} has no finite position limits; {fix}")
        lo[missing] = pair[0] if np.any(missing) else 0.0
        hi[missing] = pair[1] if np.any(missing) else 0.0
        limits[int(joint.index())] = (lo, hi)
    return limits


def _check_chain_order(chain: list[Joint], feed: Joint | None) -> None:
    """ValueError unless the plant's positions are the feed, then the chain, base to tool."""
    # positions: the feed, then the chain's joints, in the plant's order
    starts = [j.position_start() for j in ([feed] if feed is not None else []) + chain]
    if starts != sorted(starts) or any(
        b.position_start() != a.position_start() + a.num_positions()
        for a, b in zip(chain[:-1], chain[1:], strict=True)
    ):
        raise ValueError(
            "the plant's positions of the model instance are not in chain order (base to "
            "tool); a controller writes them in that order"
        )


def _chain_from_joints(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    chain: list[Joint],
    feed: Joint | None,
    tool: Frame,
    link_radius: ArrayLike | None,
    scene_graph: SceneGraph | None,
    pointing_axis: ArrayLike | None,
    limits: dict[int, tuple[np.ndarray, np.ndarray]],
    SerialChain: type[SerialChain],
) -> SerialChain:
    """The SerialChain of the joints ``chain`` (base to tool), read at q = 0."""
    ctx = plant.CreateDefaultContext()
    q_inst = plant.GetPositions(ctx, model_instance)
    for joint in chain + ([feed] if feed is not None else []):
        s = joint.position_start() - _instance_start(plant, model_instance)
        q_inst[s : s + joint.num_positions()] = 0.0
    plant.SetPositions(ctx, model_instance, q_inst)
    world = plant.world_frame()

    def pose(frame: Frame) -> np.ndarray:
        return plant.CalcRelativeTransform(ctx, world, frame).GetAsMatrix4()

    # the DOFs: (frame on parent pose in W at q = 0, axis in that frame, name, lo, hi)
    dofs = []
    for joint in chain:
        X_WF = pose(joint.frame_on_parent())
        lo, hi = limits[int(joint.index())]
        if _joint_kind(joint) == "revolute":
            axis = np.asarray(joint.revolute_axis(), float)
            dofs.append((X_WF, axis, joint.name(), lo[0], hi[0]))
        else:
            # Drake's UniversalJoint: about F's x, then about the new y, at one point
            dofs.append((X_WF, np.array([1.0, 0.0, 0.0]), f"{joint.name()}[0]", lo[0], hi[0]))
            dofs.append((X_WF, np.array([0.0, 1.0, 0.0]), f"{joint.name()}[1]", lo[1], hi[1]))
    base_body = chain[0].parent_body()
    X_WB = pose(base_body.body_frame())
    feed_range = None
    if feed is not None:
        X_WFf = pose(feed.frame_on_parent())
        axis_W = X_WFf[:3, :3] @ np.asarray(feed.translation_axis(), float)
        R = _frame_with_first_axis(axis_W / np.linalg.norm(axis_W), X_WB[:3, :3])
        X_WB = X_WB.copy()
        X_WB[:3, :3] = R
        feed_range = (
            float(feed.position_lower_limits()[0]),
            float(feed.position_upper_limits()[0]),
        )
    X_BW = np.linalg.inv(X_WB)
    X_PJ = []
    prev = X_BW
    for X_WF, *_ in dofs:
        X_PJ.append(_rigid(prev @ X_WF))
        prev = np.linalg.inv(X_WF)
    X_WT = pose(tool)
    X_JT = _rigid(prev @ X_WT)
    if pointing_axis is None:
        t = X_JT[:3, 3]
        if np.linalg.norm(t) < 1e-9:
            pointing_axis = (1.0, 0.0, 0.0)
        else:
            t_T = X_JT[:3, :3].T @ (t / np.linalg.norm(t))
            i = int(np.argmax(np.abs(t_T)))
            pointing_axis = np.zeros(3)
            pointing_axis[i] = np.sign(t_T[i])
    radii = _segment_radii(plant, model_instance, chain, dofs, tool, link_radius, scene_graph)
    try:
        arm = SerialChain(
            np.array(X_PJ), [d[1] for d in dofs], X_JT, radii, [d[3] for d in dofs],
            [d[4] for d in dofs], X_WB=X_WB, feed_range=feed_range,
            pointing_axis=pointing_axis, joint_names=[d[2] for d in dofs],
        )  # fmt: skip
    except ValueError as exc:
        raise ValueError(f"the plant's chain does not make a SerialChain: {exc}") from None
    _check_chain_fk(plant, model_instance, ctx, arm, chain, feed, tool)
    return arm


def _instance_start(plant: MultibodyPlant, model_instance: ModelInstanceIndex) -> int:
    """The first plant position of the instance (its positions are contiguous)."""
    starts = [
        plant.get_joint(j).position_start()
        for j in plant.GetJointIndices(model_instance)
        if plant.get_joint(j).num_positions() > 0
    ]
    return min(starts)


def _rigid(X: ArrayLike) -> np.ndarray:
    """X with its rotation re-orthonormalised (SVD) against accumulated round-off."""
    X = np.array(X, float)
    U, _, Vt = np.linalg.svd(X[:3, :3])
    X[:3, :3] = U @ Vt
    X[3] = (0.0, 0.0, 0.0, 1.0)
    return X


def _frame_with_first_axis(x: np.ndarray, R_hint: np.ndarray) -> np.ndarray:
    """A rotation with x as its x axis, its y axis as near R_hint's y as x allows."""
    y = R_hint[:, 1] - (R_hint[:, 1] @ x) * x
    if np.linalg.norm(y) < 1e-9:
        y = R_hint[:, 2] - (R_hint[:, 2] @ x) * x
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def _segment_radii(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    chain: list[Joint],
    dofs: list[tuple[Any, ...]],
    tool: Frame,
    link_radius: ArrayLike | None,
    scene_graph: SceneGraph | None,
) -> Any:
    """One radius per segment (joint origin to the next): given, or read from the
    collision shapes of the bodies each segment spans."""
    n = len(dofs)
    if link_radius is not None:
        return link_radius
    if scene_graph is None:
        raise ValueError(
            "the link radii are needed: pass link_radius (scalar or one per segment), or "
            "scene_graph (the plant's SceneGraph) to read them from the collision shapes"
        )
    from pydrake.multibody.tree import WeldJoint

    def welded_group(body: RigidBody) -> list[RigidBody]:
        """body and every body welded below it, not past the next moving joint."""
        out = [body]
        frontier = [body]
        while frontier:
            b = frontier.pop()
            for j in plant.GetJointIndices(model_instance):
                joint = plant.get_joint(j)
                if joint.parent_body().index() == b.index() and isinstance(joint, WeldJoint):
                    out.append(joint.child_body())
                    frontier.append(joint.child_body())
        return out

    # the DOFs' joints in order (a universal joint's two DOFs share its child body)
    owners = []
    for joint in chain:
        owners += [joint] * joint.num_positions()
    radii: list[float | None] = []
    for k in range(n):
        last_of_joint = k + 1 == n or owners[k + 1] is not owners[k]
        if not last_of_joint:
            radii.append(None)  # within a universal joint: no length
            continue
        bodies = welded_group(owners[k].child_body())
        radii.append(_collision_radius(plant, bodies, scene_graph))
    if all(r is None for r in radii):
        raise ValueError(
            "no collision geometry on the chain's bodies to read the link radii from; pass "
            "link_radius"
        )
    # a segment without shapes takes its nearest neighbour's radius
    known = [i for i, r in enumerate(radii) if r is not None]
    return [radii[i] if radii[i] is not None else radii[min(known, key=lambda k: abs(k - i))]
            for i in range(n)]  # fmt: skip


def _check_chain_fk(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    ctx: Context,
    arm: SerialChain,
    chain: list[Joint],
    feed: Joint | None,
    tool: Frame,
) -> None:
    """ValueError unless the chain's FK is the plant's at q = 0 and at random q."""
    world = plant.world_frame()
    start = _instance_start(plant, model_instance)
    rng = np.random.default_rng(0)
    q_inst = plant.GetPositions(ctx, model_instance)
    for trial in range(4):
        q = np.zeros(arm.nq) if trial == 0 else rng.uniform(arm.q_lower, arm.q_upper)
        f = (
            0.0
            if (feed is None or trial == 0)
            else float(rng.uniform(*cast("tuple[float, float]", arm.feed_range)))
        )
        i = 0
        for joint in chain:
            s = joint.position_start() - start
            q_inst[s : s + joint.num_positions()] = q[i : i + joint.num_positions()]
            i += joint.num_positions()
        if feed is not None:
            q_inst[feed.position_start() - start] = f
        plant.SetPositions(ctx, model_instance, q_inst)
        X_plant = plant.CalcRelativeTransform(ctx, world, tool).GetAsMatrix4()
        X_arm = arm.X_WB @ arm.fk(q, feed=f)
        dp = float(np.linalg.norm(X_plant[:3, 3] - X_arm[:3, 3]))
        dR = float(np.max(np.abs(X_plant[:3, :3] - X_arm[:3, :3])))
        if dp > CHAIN_FK_TOL * max(1.0, arm.length) or dR > CHAIN_FK_TOL * 10:
            raise ValueError(
                f"the chain read from the plant does not reproduce its tool pose (at q = "
                f"{np.round(q, 4).tolist()}, feed {f:.4g} m: {dp:.3g} m, {dR:.3g}); a joint "
                "type this reader does not know moves the tool"
            )


def read_arm(
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    link_radius: ArrayLike | None = None,
    scene_graph: SceneGraph | None = None,
    tool_frame: str | None = "tool",
    feed_joint: str = FEED_JOINT,
    default_limits: ArrayLike | None = None,
    allow_constraints: bool = False,
) -> SnakeArm | SerialChain:
    """The arm of a plant's model instance as the solvers take it: a :class:`SnakeArm`
    when the plant's chain follows SnakeArm's kinematics exactly (the fast Hooke
    kernels), else the :class:`drake_snake.SerialChain` of :func:`chain_from_plant`."""
    if feed_joint == FEED_JOINT and tool_frame is not None:
        try:
            return arm_from_plant(plant, model_instance, link_radius, scene_graph, tool_frame)
        except ValueError:
            pass
    return chain_from_plant(
        plant, model_instance, link_radius, scene_graph, tool_frame, feed_joint,
        default_limits=default_limits, allow_constraints=allow_constraints,
    )  # fmt: skip


def segment_bodies(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex, chain: SerialChain
) -> list[list[RigidBody]]:
    """For each segment of a :class:`drake_snake.SerialChain` read from this plant (its
    joint names), the bodies it spans: the child body of the segment's joint and the
    bodies welded below it (a universal joint's first axis spans none)."""
    from pydrake.multibody.tree import WeldJoint

    joints = [plant.get_joint(j) for j in plant.GetJointIndices(model_instance)]
    by_name = {j.name(): j for j in joints}
    out: list[list[RigidBody]] = []
    for k, name in enumerate(chain.joint_names):
        base = name.split("[")[0]
        joint = by_name.get(base)
        next_base = chain.joint_names[k + 1].split("[")[0] if k + 1 < chain.nq else None
        if joint is None or next_base == base:
            out.append([])
            continue
        group = [joint.child_body()]
        frontier = [joint.child_body()]
        while frontier:
            b = frontier.pop()
            for jt in joints:
                if jt.parent_body().index() == b.index() and isinstance(jt, WeldJoint):
                    group.append(jt.child_body())
                    frontier.append(jt.child_body())
        out.append(group)
    return out


def chain_differences(
    arm: SerialChain,
    plant: MultibodyPlant,
    model_instance: ModelInstanceIndex,
    tool_frame: str | None = "tool",
    feed_joint: str = FEED_JOINT,
) -> list[str]:
    """What differs between the SerialChain ``arm`` and the chain the plant's model
    instance holds (:func:`chain_from_plant`): a list of sentences, empty when the two
    put the tool at the same world pose for random q (and feeds) and the arm's joint
    limits and feed range lie within the plant's. An arm with a feed is compared with
    the plant's one prismatic joint when the instance has none named ``feed_joint``."""
    if arm.has_feed and not plant.HasJointNamed(feed_joint, model_instance):
        sliding = [
            plant.get_joint(j).name()
            for j in plant.GetJointIndices(model_instance)
            if plant.get_joint(j).type_name() == "prismatic"
        ]
        if len(sliding) == 1:
            feed_joint = sliding[0]
    try:
        plant_arm = chain_from_plant(
            plant, model_instance, link_radius=arm.link_radii, tool_frame=tool_frame,
            feed_joint=feed_joint,
            default_limits=(float(np.min(arm.q_lower)), float(np.max(arm.q_upper))),
        )  # fmt: skip
    except ValueError as exc:
        return [f"cannot read the chain from the plant: {exc}"]
    if arm.nq != plant_arm.nq:
        return [f"nq: the arm has {arm.nq} joints, the plant {plant_arm.nq}"]
    out = []
    if arm.has_feed != plant_arm.has_feed:
        out.append("feed_range: one of the arm and the plant has a base feed, the other none")
    rng = np.random.default_rng(1)
    worst = 0.0
    for trial in range(4):
        q = np.zeros(arm.nq) if trial == 0 else rng.uniform(arm.q_lower, arm.q_upper)
        X_a = arm.X_WB @ arm.fk(q)
        X_p = plant_arm.X_WB @ plant_arm.fk(q)
        worst = max(worst, float(np.max(np.abs(X_a - X_p))))
    if worst > CHAIN_FK_TOL * max(1.0, arm.length) * 10:
        out.append(
            f"kinematics: the arm's tool pose differs from the plant's by {worst:.3g} "
            "(largest pose-matrix entry) at the same q"
        )
    below = plant_arm.q_lower - arm.q_lower
    above = arm.q_upper - plant_arm.q_upper
    if np.any(below > 1e-9) or np.any(above > 1e-9):
        i = int(np.argmax(np.maximum(below, above)))
        out.append(
            f"joint limits of q[{i}] ({arm.joint_names[i]}): the arm allows "
            f"[{arm.q_lower[i]:.6g}, {arm.q_upper[i]:.6g}] rad, the plant "
            f"[{plant_arm.q_lower[i]:.6g}, {plant_arm.q_upper[i]:.6g}] rad"
        )
    if arm.has_feed and plant_arm.has_feed:
        lo, hi = cast("tuple[float, float]", arm.feed_range)
        plo, phi = cast("tuple[float, float]", plant_arm.feed_range)
        if plo - lo > 1e-9 or hi - phi > 1e-9:
            out.append(
                f"feed_range: the arm allows [{lo:.6g}, {hi:.6g}] m, the plant "
                f"[{plo:.6g}, {phi:.6g}] m"
            )
    return out


def add_arm_model(
    plant: MultibodyPlant,
    model: str,
    root: str = "base",
    X_W_root: Any = None,
    model_name: str | None = None,
) -> ModelInstanceIndex:
    """Add the robot of the URDF / SDFormat file or ``package://`` URL ``model`` to
    ``plant`` (not yet finalized), its body ``root`` welded to the world at ``X_W_root``
    (4x4 or RigidTransform; None: the origin); returns its ModelInstanceIndex. The
    parser knows the ``drake_snake`` package."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser

    if not isinstance(model, str) or not model:
        raise ValueError(f"model must be a package:// URL or a file path, got {model!r}")
    if plant.is_finalized():
        raise ValueError("plant is finalized: add the arm before plant.Finalize()")
    parser = Parser(plant)
    if model_name is not None:
        parser.SetAutoRenaming(False)
    add_package(parser.package_map())
    if "://" in model:
        instances = parser.AddModels(url=model)
    else:
        if not Path(model).is_file():
            raise ValueError(f"model file {model!r} does not exist")
        instances = parser.AddModels(file_name=model)
    if len(instances) != 1:
        raise ValueError(f"model {model!r} holds {len(instances)} models; the arm is one")
    (instance,) = instances
    if not plant.HasBodyNamed(root, instance):
        raise ValueError(f"model {model!r} has no body {root!r} to weld (arm.root)")
    X = RigidTransform() if X_W_root is None else X_W_root
    if not isinstance(X, RigidTransform):
        X = RigidTransform(np.asarray(X, float))
    plant.WeldFrames(plant.world_frame(), plant.GetBodyByName(root, instance).body_frame(), X)
    return instance
