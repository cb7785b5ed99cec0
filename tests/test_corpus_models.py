"""The snake-robot corpus in models/corpus/: each model loads by package:// URL into a
MultibodyPlant and its kinematics are the ones its design (models/corpus/README.md) says.

The forward kinematics the plants are checked against is written here from the design
numbers alone (numpy; nothing read from the plant), one chain of fixed transforms and
joint motions per model.
"""

from __future__ import annotations

import fnmatch
import functools
import math
import xml.etree.ElementTree as ET
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from drake_snake.resources import PACKAGE_NAME, add_package, models_dir

REPO = Path(__file__).resolve().parents[1]
HALF_PI = math.pi / 2
X_AXIS, Y_AXIS, Z_AXIS = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


# ------------------------------------------------------------ independent kinematics
def _rot(axis, angle):
    """Rotation matrix of ``angle`` about ``axis`` (any length), Rodrigues' formula."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _rpy(roll, pitch, yaw):
    """URDF/SDFormat rpy: fixed-axis x, then y, then z."""
    return _rot(Z_AXIS, yaw) @ _rot(Y_AXIS, pitch) @ _rot(X_AXIS, roll)


def _pose(xyz, rpy=(0.0, 0.0, 0.0)):
    X = np.eye(4)
    X[:3, :3] = _rpy(*rpy)
    X[:3, 3] = xyz
    return X


def _revolute(axis, angle):
    X = np.eye(4)
    X[:3, :3] = _rot(axis, angle)
    return X


def _prismatic(axis, distance):
    X = np.eye(4)
    X[:3, 3] = distance * np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return X


@dataclass(frozen=True)
class Dof:
    """One joint coordinate: position ``index`` of joint ``joint``, moving about/along ``axis``."""

    joint: str
    index: int
    kind: str  # "revolute" or "prismatic"
    axis: tuple
    lower: float
    upper: float


def _fk(chain, q):
    """X_RT (root frame to tool) of a chain of 4x4 poses and Dofs; q maps (joint, index)."""
    X = np.eye(4)
    for step in chain:
        if isinstance(step, Dof):
            move = _revolute if step.kind == "revolute" else _prismatic
            X = X @ move(step.axis, q[step.joint, step.index])
        else:
            X = X @ step
    return X


# ------------------------------------------------------------ the designs
@dataclass(frozen=True)
class Design:
    file: str
    root: str  # the body the user welds to the world
    chain: tuple  # poses and Dofs, root to tool
    p_RT0: tuple  # the tool at q = 0, in the root frame (the design's intent)
    R_RT0: np.ndarray
    link_radius: float
    n_links: int  # moving bodies with a capsule or cylinder along them
    actuated: bool = True  # False: Drake gives this model's joints no actuator
    q0_tol: float = 1e-12  # of the q = 0 pose against the design's intent

    @property
    def dofs(self):
        return [s for s in self.chain if isinstance(s, Dof)]


ALT_PITCH, ALT_LIMIT = 0.06, math.radians(60.0)


def _alternating_chain(n, feed, pitch=ALT_PITCH, limit=ALT_LIMIT, first=ALT_PITCH):
    """Joints ``pitch`` apart (the first ``first`` past the root), each frame rolled 90
    deg, the tool ``pitch`` past the last joint."""
    chain = [Dof("insert", 0, "prismatic", X_AXIS, 0.0, 1.5)] if feed else []
    for k in range(n):
        chain.append(_pose((first if k == 0 else pitch, 0, 0), (0.0 if k == 0 else HALF_PI, 0, 0)))
        chain.append(Dof(f"joint_{k}", 0, "revolute", Z_AXIS, -limit, limit))
    chain.append(_pose((pitch, 0, 0)))
    return tuple(chain)


def _universal_chain():
    lim = math.radians(45.0)
    chain = []
    for k in range(10):
        chain.append(_pose((0.0 if k == 0 else 0.2, 0, 0)))
        chain.append(Dof(f"hooke_{k}", 0, "revolute", Z_AXIS, -lim, lim))
        chain.append(Dof(f"hooke_{k}", 1, "revolute", Y_AXIS, -lim, lim))
    chain.append(_pose((0.2, 0, 0)))
    return tuple(chain)


def _pitch_first_chain():
    lim = math.radians(50.0)
    chain = []
    for k in range(8):
        chain.append(_pose((0.0 if k == 0 else 0.15, 0, 0)))
        chain.append(Dof(f"pitch_{k}", 0, "revolute", (0.0, -1.0, 0.0), -lim, lim))
        chain.append(Dof(f"yaw_{k}", 0, "revolute", Z_AXIS, -lim, lim))
    chain.append(_pose((0.15, 0, 0)))
    return tuple(chain)


# link frame pose in its parent's (as written, 4 decimals), axis in the link frame, limits
CAD_JOINTS = (
    ((0, 0, 0.05), (0, -1.5708, 0), X_AXIS, -2.9671, 2.9671),
    ((0.25, 0, 0), (1.5708, 0, 0), Z_AXIS, -2.0944, 1.5708),
    ((0.18, 0, 0), (0.5236, 0, 0), Z_AXIS, -2.0944, 2.0944),
    ((0.22, 0, 0), (0, 0, 0), X_AXIS, -2.618, 2.618),
    ((0.15, 0, 0), (1.0472, 0, 0), Z_AXIS, -1.5708, 1.5708),
    ((0.2, 0, 0), (-0.7854, 0, 0), (0.5, 0.0, 0.866025), -2.3562, 2.3562),
    ((0.12, 0, 0), (0, 0, 0), (0.0, 0.6, 0.8), -1.0472, 1.9199),
)
CAD_TOOL = ((0.1, 0, 0), (0, 1.5708, 0))


def _cad_chain():
    chain = []
    for k, (xyz, rpy, axis, lo, hi) in enumerate(CAD_JOINTS):
        chain.append(_pose(xyz, rpy))
        chain.append(Dof(f"joint_{k + 1}", 0, "revolute", axis, lo, hi))
    chain.append(_pose(*CAD_TOOL))
    return tuple(chain)


# 15 (16 modules), 11 (12 modules) or 19 (20 modules) quarter rolls about x: the tool
# is rolled -90 deg
_ROLLED = _rot(X_AXIS, -HALF_PI)

DESIGNS = {
    d.file: d
    for d in (
        Design(
            "alternating_snake_16.urdf",
            "base",
            _alternating_chain(16, feed=False),
            (16 * ALT_PITCH + ALT_PITCH, 0, 0),
            _ROLLED,
            0.02,
            16,
        ),
        Design(
            "alternating_snake_20.urdf",
            "base",
            # the paper arm's length: joint 0 at the root, 20 x 0.1 m, +-45 deg
            _alternating_chain(20, feed=False, pitch=0.1, limit=math.pi / 4, first=0.0),
            (2.0, 0, 0),
            _ROLLED,
            0.0275,
            20,
        ),
        Design(
            "welded_snake_16.urdf",
            "base",
            _alternating_chain(16, feed=False),
            (16 * ALT_PITCH + ALT_PITCH, 0, 0),
            _ROLLED,
            0.02,
            48,
        ),
        Design(
            "paper_arm_universal.sdf",
            "base",
            _universal_chain(),
            (2.0, 0, 0),
            np.eye(3),
            0.0275,
            10,
            actuated=False,
        ),
        Design(
            "cad_arm_7.sdf",
            "base",
            _cad_chain(),
            # straight up from the 0.05 m pedestal; the tool's z along the arm, its x
            # turned by the links' rolls (90 + 30 + 60 - 45 = 135 deg) about it
            (0, 0, 0.05 + 0.25 + 0.18 + 0.22 + 0.15 + 0.2 + 0.12 + 0.1),
            _rot(Z_AXIS, math.radians(135.0)),
            0.03,
            7,
            # the file's angles are 4-decimal roundings (1.5708 for pi/2)
            q0_tol=1e-5,
        ),
        Design(
            "pitch_first_arm.sdf",
            "base",
            _pitch_first_chain(),
            (8 * 0.15, 0, 0),
            np.eye(3),
            0.025,
            8,
        ),
        Design(
            "fed_alternating_snake.sdf",
            "rail",
            _alternating_chain(12, feed=True),
            (12 * ALT_PITCH + ALT_PITCH, 0, 0),
            _ROLLED,
            0.02,
            13,
        ),
    )
}


# ------------------------------------------------------------ the plants
@dataclass
class Loaded:
    plant: object
    scene_graph: object
    instance: object
    tool: object
    root: object


@functools.cache
def _load(file):
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    design = DESIGNS[file]
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url=f"package://{PACKAGE_NAME}/corpus/{file}")
    root = plant.GetFrameByName(design.root, instance)
    plant.WeldFrames(plant.world_frame(), root)
    plant.Finalize()
    return Loaded(plant, scene_graph, instance, plant.GetFrameByName("tool", instance), root)


def _moving_joints(loaded):
    plant = loaded.plant
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(loaded.instance)]
    return [j for j in joints if j.num_positions() > 0]


def _plant_q(loaded, design, q):
    """The plant's position vector for design coordinates q[(joint, index)]."""
    plant = loaded.plant
    x = np.full(plant.num_positions(), np.nan)
    for dof in design.dofs:
        joint = plant.GetJointByName(dof.joint, loaded.instance)
        x[joint.position_start() + dof.index] = q[dof.joint, dof.index]
    assert not np.isnan(x).any(), "a plant position is not a joint of the design"
    return x


def _X_RT(loaded, x):
    plant = loaded.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, x)
    return plant.CalcRelativeTransform(context, loaded.root, loaded.tool).GetAsMatrix4()


@pytest.fixture(params=sorted(DESIGNS))
def model(request):
    return DESIGNS[request.param], _load(request.param)


# ------------------------------------------------------------ tests
def test_corpus_holds_exactly_the_designed_models():
    files = sorted(p.name for p in (models_dir() / "corpus").iterdir() if p.suffix != ".md")
    assert files == sorted(DESIGNS)


def test_corpus_is_package_data():
    """pyproject's package-data globs for drake_snake.models cover every corpus model."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["drake_snake.models"]
    for file in DESIGNS:
        assert any(fnmatch.fnmatch(f"corpus/{file}", p) for p in patterns), file


def test_joints_positions_and_limits(model):
    design, loaded = model
    plant = loaded.plant
    joints = _moving_joints(loaded)
    assert plant.num_positions() == len(design.dofs)
    assert {j.name() for j in joints} == {d.joint for d in design.dofs}
    for dof in design.dofs:
        joint = plant.GetJointByName(dof.joint, loaded.instance)
        lower = joint.position_lower_limits()[dof.index]
        upper = joint.position_upper_limits()[dof.index]
        if design.actuated:
            assert (lower, upper) == (dof.lower, dof.upper), dof.joint
        else:
            # Drake's SDFormat parser drops a universal joint's limits (checked in the
            # file by test_universal_joints_carry_limits_in_the_file)
            assert (lower, upper) == (-np.inf, np.inf), dof.joint


def test_every_single_dof_joint_is_actuated(model):
    design, loaded = model
    plant = loaded.plant
    actuated = {
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(loaded.instance)
    }
    single = {j.name() for j in _moving_joints(loaded) if j.num_positions() == 1}
    if design.actuated:
        assert actuated == single == {d.joint for d in design.dofs}
        assert plant.num_actuators() == len(design.dofs)
    else:
        # MultibodyPlant actuates single-dof joints only: no universal joint has one
        assert plant.num_actuators() == 0 and not single


def test_universal_joints_carry_limits_in_the_file():
    root = ET.parse(models_dir() / "corpus" / "paper_arm_universal.sdf").getroot()
    joints = root.findall(".//joint")
    assert len(joints) == 10 and all(j.get("type") == "universal" for j in joints)
    for joint in joints:
        for tag, axis in (("axis", "0 0 1"), ("axis2", "0 1 0")):
            element = joint.find(tag)
            assert element.findtext("xyz").split() == axis.split()
            lower = float(element.findtext("limit/lower"))
            upper = float(element.findtext("limit/upper"))
            assert lower == pytest.approx(-math.pi / 4, abs=1e-15)
            assert upper == pytest.approx(math.pi / 4, abs=1e-15)


def test_universal_joint_rotates_about_axis_then_the_moved_axis2():
    """Drake's universal joint: R = R_axis(q0) R_axis2(q1), axis2 carried by the first turn."""
    loaded = _load("paper_arm_universal.sdf")
    plant = loaded.plant
    context = plant.CreateDefaultContext()
    joint = plant.GetJointByName("hooke_0", loaded.instance)
    joint.set_angles(context, [0.3, -0.4])
    R = plant.CalcRelativeTransform(
        context, loaded.root, plant.GetFrameByName("link_0", loaded.instance)
    ).rotation()
    np.testing.assert_allclose(R.matrix(), _rot(Z_AXIS, 0.3) @ _rot(Y_AXIS, -0.4), atol=1e-15)
    assert np.abs(R.matrix() - _rot(Y_AXIS, -0.4) @ _rot(Z_AXIS, 0.3)).max() > 0.05


def test_tool_frame_and_collision_geometry(model):
    from pydrake.geometry import Capsule, Cylinder, Sphere

    design, loaded = model
    plant = loaded.plant
    inspector = loaded.scene_graph.model_inspector()
    fixed = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
    moving = [
        plant.get_body(b)
        for b in plant.GetBodyIndices(loaded.instance)
        if plant.get_body(b).index() not in fixed
    ]
    assert loaded.tool.name() == "tool"
    # the tool rides on the last moving body (directly, or by a weld)
    assert loaded.tool.body().index() not in fixed
    links = set()
    for body in moving:
        inertia = body.default_spatial_inertia()
        assert body.default_mass() > 0 and inertia.IsPhysicallyValid(), body.name()
        if body.name() == "tool":
            continue  # a mount point on a fixed joint, with no extent
        ids = plant.GetCollisionGeometriesForBody(body)
        assert ids, f"{body.name()} has no collision geometry"
        for gid in ids:
            shape = inspector.GetShape(gid)
            assert isinstance(shape, (Capsule, Cylinder, Sphere)), body.name()
            assert shape.radius() == design.link_radius, body.name()
            if isinstance(shape, (Capsule, Cylinder)):
                links.add(body.name())
                # laid along the body's x, the link direction
                z_B = inspector.GetPoseInFrame(gid).rotation().matrix()[:, 2]
                assert abs(z_B[0]) == pytest.approx(1.0, abs=1e-8), body.name()
        assert plant.GetVisualGeometriesForBody(body), f"{body.name()} has no visual"
    assert len(links) == design.n_links


def test_tool_at_zero_is_the_design(model):
    design, loaded = model
    X = _X_RT(loaded, np.zeros(loaded.plant.num_positions()))
    np.testing.assert_allclose(X[:3, 3], design.p_RT0, rtol=0, atol=design.q0_tol)
    np.testing.assert_allclose(X[:3, :3], design.R_RT0, rtol=0, atol=design.q0_tol)


def test_fk_matches_the_design_at_random_q(model):
    design, loaded = model
    rng = np.random.default_rng(zlib.crc32(design.file.encode()))
    for _ in range(5):
        q = {(d.joint, d.index): rng.uniform(d.lower, d.upper) for d in design.dofs}
        X = _X_RT(loaded, _plant_q(loaded, design, q))
        X_ref = _fk(design.chain, q)
        np.testing.assert_allclose(X[:3, 3], X_ref[:3, 3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(X[:3, :3], X_ref[:3, :3], rtol=0, atol=1e-12)


def test_welded_modules_move_like_single_bodies():
    """The three-body modules reproduce the one-body modules' tool pose at the same q."""
    rng = np.random.default_rng(7)
    a, w = _load("alternating_snake_16.urdf"), _load("welded_snake_16.urdf")
    design = DESIGNS["alternating_snake_16.urdf"]
    q = {(d.joint, d.index): rng.uniform(d.lower, d.upper) for d in design.dofs}
    np.testing.assert_allclose(
        _X_RT(a, _plant_q(a, design, q)), _X_RT(w, _plant_q(w, design, q)), rtol=0, atol=1e-12
    )
