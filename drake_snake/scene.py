"""The arm, a pipe and obstacles in a MultibodyPlant/SceneGraph (paper §5.3-5.4 scenes).

SceneGraph's signed distance treats a mesh as its convex hull, so a pipe given as
one tube mesh would look solid. The wall is therefore a ring of thin boxes around
every centerline segment (convex pieces), and the smooth tube mesh is registered
for illustration only.

Geometry of the wall: the ``pieces`` boxes around a segment have their inner faces
tangent to the bore (distance exactly ``radius`` from the centerline at the face's
middle), so every box lies outside the bore and the polygonal cross-section
circumscribes the circle. SceneGraph's clearance is therefore never smaller than the
analytic clearance of :class:`drake_snake.Pipe` (never pessimistic) and exceeds it by
at most the polygon's excess ``radius * (1 / cos(pi / pieces) - 1)`` (2.7 mm for a
140 mm bore with 16 pieces), see :func:`wall_excess`. At each interior vertex the
boxes are cut back to the miter plane (the bisector of the two segments), so no box
of one segment reaches into the bore of the next; the last segment's ring runs on
past the far end and a plate closes it, as the analytic model's end cap does.

A blended pipe's analytic polyline samples its arcs very finely (10 um chords); the
wall follows a coarser sampling of the same arcs (``WALL_CHORD`` chords) with its
radius raised by the two chord errors, which keeps the true bore inside the wall at
the cost of a few more millimetres of optimism on the outside of a bend.

Contact and queries: the fine pieces are what SceneGraph's clearance is measured
against. A plant that only needs the wall for contact can take a coarse ring instead
(``add_scene(..., pipe_wall="contact")``: ``CONTACT_PIECES`` boxes around segments of
``CONTACT_CHORD`` chords, the radius raised by that chord, only the pieces within
the arm's reach of wherever its base can be: on a base feed, anywhere along the
feed's stroke), which also lies outside the bore: the physics keeps the arm out of
the wall at the cost of up to ``wall_excess(radius, CONTACT_PIECES)`` plus the chord
of slack, at a fraction of the contact cost. The queries here
(:class:`EnvironmentQuery`) ask SceneGraph for the signed distance of each arm
geometry to the environment geometries that can come within the query distance,
pair by pair (the pairwise query does not apply collision filters; pairs that
SceneGraph filters are skipped unless named query-only).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import numpy as np
from pydrake.common import MemoryFile
from pydrake.geometry import (
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    InMemoryMesh,
    Mesh,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import CoulombFriction

from drake_snake._jit import jit
from drake_snake.arm import SnakeArm, check_finite_array
from drake_snake.chain import SerialChain
from drake_snake.model import add_arm
from drake_snake.scenario import OBSTACLE_SHAPES

if TYPE_CHECKING:
    from drake_snake.pipe import Pipe
    from drake_snake.scenario import ObstacleConfig

__all__ = [
    "EnvironmentPair",
    "EnvironmentQuery",
    "SceneRecord",
    "add_obstacle",
    "add_pipe",
    "add_scene",
    "arm_geometry_ids",
    "arm_link_of_geometry",
    "clearance_from_query",
    "clearances_from_query",
    "environment_pairs",
    "pipe_wall_boxes",
    "tube_mesh",
    "wall_excess",
    "wall_polyline",
]

#: Default ring size and wall thickness of the pipe's convex pieces.
WALL_PIECES = 16
WALL_THICKNESS = 0.01
#: Chord error (m) of the coarser arc sampling that the wall of a blended pipe follows.
WALL_CHORD = 1e-3
#: Ring size and chord error (m) of the coarse contact wall (see the module docstring).
CONTACT_PIECES = 6
CONTACT_CHORD = 0.01
#: Slack (m) of the pre-test that picks the pairs SceneGraph is asked about.
CANDIDATE_SLACK = 1e-4
#: Bound of the golden-section steps of that pre-test (each shrinks the bracket by 0.618).
GOLDEN_ITERATIONS = 40
#: Pieces shorter than this after the miter cut are dropped (m).
MIN_PIECE_LENGTH = 1e-4
PIPE_RGBA = np.array([0.55, 0.7, 0.85, 0.25])
OBSTACLE_RGBA = np.array([0.8, 0.2, 0.2, 0.8])
_FRICTION = CoulombFriction(0.5, 0.5)


@dataclass(frozen=True)
class SceneRecord:
    """What :func:`add_scene` registered: the arm instance and the geometry ids by role."""

    arm_instance: object
    arm_geometry_ids: tuple
    pipe_geometry_ids: tuple
    obstacle_geometry_ids: tuple
    obstacle_names: tuple
    #: the coarse contact ring's ids (then also in pipe_geometry_ids, instead of the
    #: fine pieces); empty with the fine wall
    pipe_contact_geometry_ids: tuple = ()

    @property
    def environment_geometry_ids(self) -> tuple[Any, ...]:
        return self.pipe_geometry_ids + self.obstacle_geometry_ids


def wall_excess(radius: float, pieces: int = WALL_PIECES) -> float:
    """How much farther the polygonal wall's corners are than the bore radius (m)."""
    return radius * (1.0 / math.cos(math.pi / pieces) - 1.0)


def _perpendicular(t):
    trial = np.array([0.0, 0.0, 1.0]) if abs(t[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e = trial - np.dot(trial, t) * t
    return e / np.linalg.norm(e)


def _segment_frames(vertices):
    """Unit tangents and rotation-minimising normals e1 of each segment of a polyline."""
    d = np.diff(vertices, axis=0)
    lengths = np.linalg.norm(d, axis=1)
    if np.any(lengths < 1e-12):
        raise ValueError("pipe vertices must not repeat (zero-length segment)")
    t = d / lengths[:, None]
    e1 = np.empty_like(t)
    e1[0] = _perpendicular(t[0])
    for i in range(1, len(t)):
        # parallel transport: remove the new tangent's component and renormalise, so
        # the rings of consecutive segments stay aligned around the bend
        e = e1[i - 1] - np.dot(e1[i - 1], t[i]) * t[i]
        n = np.linalg.norm(e)
        e1[i] = e / n if n > 1e-9 else _perpendicular(t[i])
    return t, lengths, e1


def _miters(t):
    """Miter-plane normals at every vertex (the entry and exit planes at the ends)."""
    m = np.empty((len(t) + 1, 3))
    m[0], m[-1] = t[0], t[-1]
    for i in range(1, len(t)):
        b = t[i - 1] + t[i]
        nb = np.linalg.norm(b)
        if nb < 1e-9:
            raise ValueError(f"pipe centerline turns back on itself at vertex {i}")
        m[i] = b / nb
    return m


def _check_vertices(vertices, radius):
    V = check_finite_array("vertices", vertices, (None, 3))
    if V.shape[0] < 2:
        raise ValueError("a pipe needs at least 2 vertices")
    if not math.isfinite(radius) or radius <= 0.0:
        raise ValueError(f"radius must be positive and finite, got {radius!r}")
    return V


def pipe_wall_boxes(
    vertices: Any,
    radius: float,
    pieces: int = WALL_PIECES,
    thickness: float = WALL_THICKNESS,
    cap: bool = True,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The wall's convex pieces: a list of (X_WP 4x4, size (3,)) boxes.

    ``vertices`` is the centerline polyline (world frame). Box frame axes: x along the
    segment, y along the wall (tangential), z radially outward; the inner face is at
    ``radius`` from the centerline. With ``cap`` the last ring runs ``radius +
    thickness`` past the far end and a square plate at ``radius`` beyond it closes it.
    """
    V = _check_vertices(vertices, radius)
    if isinstance(pieces, bool) or not isinstance(pieces, int) or pieces < 3:
        raise ValueError(f"pieces must be an integer >= 3, got {pieces!r}")
    if not math.isfinite(thickness) or thickness <= 0.0:
        raise ValueError(f"thickness must be positive and finite, got {thickness!r}")
    t, lengths, e1 = _segment_frames(V)
    miters = _miters(t)
    # wide enough that neighbouring boxes meet at their outer edges (no gap to leak
    # through); the extra width lies outside the bore anyway (every box is in p.u >= r)
    half_width = (radius + thickness) * math.tan(math.pi / pieces)
    boxes = []
    last = len(t) - 1
    for i in range(len(t)):
        ti, e = t[i], e1[i]
        e2 = np.cross(ti, e)
        m0, m1 = miters[i], miters[i + 1]
        extra = radius + thickness if (cap and i == last) else 0.0
        for k in range(pieces):
            phi = 2.0 * math.pi * k / pieces
            u = math.cos(phi) * e + math.sin(phi) * e2
            b = np.cross(u, ti)
            s0, s1 = -math.inf, math.inf
            for rho in (radius, radius + thickness):
                for sigma in (-half_width, half_width):
                    off = rho * u + sigma * b
                    # keep every corner on the segment's side of both miter planes
                    s0 = max(s0, -np.dot(off, m0) / np.dot(ti, m0))
                    s1 = min(s1, lengths[i] - np.dot(off, m1) / np.dot(ti, m1))
            if i == last:
                s1 = lengths[i] + extra
            if s1 - s0 < MIN_PIECE_LENGTH:
                continue
            X = np.eye(4)
            X[:3, :3] = np.column_stack([ti, b, u])
            X[:3, 3] = V[i] + 0.5 * (s0 + s1) * ti + (radius + 0.5 * thickness) * u
            boxes.append((X, np.array([s1 - s0, 2.0 * half_width, thickness])))
    if cap:
        ti, e = t[last], e1[last]
        X = np.eye(4)
        X[:3, :3] = np.column_stack([e, np.cross(ti, e), ti])
        X[:3, 3] = V[-1] + (radius + 0.5 * thickness) * ti
        side = 2.0 * (radius + thickness) / math.cos(math.pi / pieces)
        boxes.append((X, np.array([side, side, thickness])))
    return boxes


def tube_mesh(vertices: Any, radius: float, sides: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """A mitered tube of the bore's radius around the polyline: (points (n,3), faces (m,3)).

    The ring at each vertex is the intersection of the segment's cylinder with the
    miter plane, so the surface is exactly the analytic bore along the polyline.
    Faces are wound outward.
    """
    V = _check_vertices(vertices, radius)
    t, _, e1 = _segment_frames(V)
    miters = _miters(t)
    phis = 2.0 * math.pi * np.arange(sides) / sides
    rings = []
    for j in range(len(V)):
        i = min(j, len(t) - 1)  # the segment whose cylinder is cut by miter plane j
        ti, e = t[i], e1[i]
        e2 = np.cross(ti, e)
        u = np.cos(phis)[:, None] * e + np.sin(phis)[:, None] * e2
        s = -radius * (u @ miters[j]) / np.dot(ti, miters[j])
        rings.append(V[j] + radius * u + s[:, None] * ti)
    points = np.vstack(rings)
    faces = []
    for j in range(len(V) - 1):
        a, b = j * sides, (j + 1) * sides
        for k in range(sides):
            k1 = (k + 1) % sides
            faces.append((a + k, a + k1, b + k1))
            faces.append((a + k, b + k1, b + k))
    return points, np.array(faces, dtype=np.int32)


def _obj_text(points, faces):
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in points]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


def _to_world(V_B, X_WB):
    return np.asarray(V_B, dtype=float) @ X_WB[:3, :3].T + X_WB[:3, 3]


def wall_polyline(pipe: Pipe, chord: float = WALL_CHORD) -> tuple[np.ndarray, float]:
    """(vertices (m, 3) in the pipe's frame, radius) that the wall's pieces follow.

    A sharp pipe's own polyline and radius; for a blended pipe a sampling of its arcs
    with ``WALL_CHORD`` chords, the radius raised by that and the pipe's own chord error
    (so the true bore lies inside the wall).
    """
    if pipe.blend_radius <= 0.0:
        return np.asarray(pipe.vertices, dtype=float), float(pipe.radius)
    coarse = type(pipe)(pipe.centerline, pipe.radius, pipe.blend_radius, chord_tolerance=chord)
    return np.asarray(coarse.vertices), float(pipe.radius + chord + pipe.chord_tolerance)


def add_pipe(
    plant: Any,
    pipe: Pipe,
    X_WB: Any = None,
    pieces: int = WALL_PIECES,
    thickness: float = WALL_THICKNESS,
    name: str = "pipe",
) -> tuple[Any, ...]:
    """Register ``pipe`` (a :class:`drake_snake.Pipe` in the base frame) on the world body.

    The wall's boxes are collision geometry; the tube mesh (semi-transparent) is
    visual. Returns the tuple of the wall's collision GeometryIds.
    """
    X_WB = np.eye(4) if X_WB is None else np.asarray(X_WB, dtype=float)
    V_B, wall_radius = wall_polyline(pipe)
    V = _to_world(V_B, X_WB)
    world = plant.world_body()
    ids = []
    for j, (X, size) in enumerate(pipe_wall_boxes(V, wall_radius, pieces, thickness)):
        ids.append(
            plant.RegisterCollisionGeometry(
                world, RigidTransform(X), Box(*size), f"{name}_wall_{j}", _FRICTION
            )
        )
    add_pipe_illustration(plant, pipe, X_WB, name)
    return tuple(ids)


def add_pipe_illustration(plant: Any, pipe: Pipe, X_WB: Any = None, name: str = "pipe") -> None:
    """Register the semi-transparent tube mesh of ``pipe`` (base frame) as visual geometry."""
    X_WB = np.eye(4) if X_WB is None else np.asarray(X_WB, dtype=float)
    V = _to_world(wall_polyline(pipe)[0], X_WB)
    points, faces = tube_mesh(V, float(pipe.radius))
    obj = MemoryFile(_obj_text(points, faces), ".obj", f"{name}.obj")
    mesh = Mesh(InMemoryMesh(mesh_file=obj))
    plant.RegisterVisualGeometry(
        plant.world_body(), RigidTransform(), mesh, f"{name}_illustration", PIPE_RGBA
    )


def _segment_distance(p, a, b):
    """Distance from point p to the segment a-b."""
    d = b - a
    dd = float(d @ d)
    t = 0.0 if dd == 0.0 else min(max(float((p - a) @ d) / dd, 0.0), 1.0)
    return float(np.linalg.norm(p - a - t * d))


def add_pipe_contact_ring(
    plant: Any,
    pipe: Pipe,
    X_WB: Any = None,
    reach: float = math.inf,
    pieces: int = CONTACT_PIECES,
    chord: float = CONTACT_CHORD,
    name: str = "pipe",
    feed_range: Any = None,
) -> tuple[Any, ...]:
    """Register the coarse contact ring of ``pipe`` (base frame) on the world body: the
    boxes of :func:`pipe_wall_boxes` around a ``chord`` sampling of the centerline,
    leaving out every box no point of which is within ``reach`` of a place the base
    can be: its origin, or with ``feed_range=(lo, hi)`` (m) anywhere on the feed's
    stroke along B's x axis from ``lo`` to ``hi``. Returns their GeometryIds."""
    X_WB = np.eye(4) if X_WB is None else np.asarray(X_WB, dtype=float)
    V_B, radius = wall_polyline(pipe, chord)
    V = _to_world(V_B, X_WB)
    lo, hi = (0.0, 0.0) if feed_range is None else (float(v) for v in feed_range)
    a_W = X_WB[:3, 3] + lo * X_WB[:3, 0]
    b_W = X_WB[:3, 3] + hi * X_WB[:3, 0]
    world = plant.world_body()
    ids = []
    for j, (X, size) in enumerate(pipe_wall_boxes(V, radius, pieces, WALL_THICKNESS)):
        # the box lies within half its diagonal of its center
        if _segment_distance(X[:3, 3], a_W, b_W) - 0.5 * np.linalg.norm(size) > reach:
            continue
        ids.append(
            plant.RegisterCollisionGeometry(
                world, RigidTransform(X), Box(*size), f"{name}_contact_{j}", _FRICTION
            )
        )
    return tuple(ids)


def _obstacle_shape(shape, size):
    size = check_finite_array("obstacle size", size, (None,))
    if np.any(size <= 0.0):
        raise ValueError(f"obstacle size must be positive, got {size.tolist()}")
    if shape == "box":
        if size.shape != (3,):
            raise ValueError(f"a box obstacle needs size [lx, ly, lz], got {size.tolist()}")
        return Box(*size)
    if shape == "sphere":
        if size.shape != (1,):
            raise ValueError(f"a sphere obstacle needs size [r], got {size.tolist()}")
        return Sphere(size[0])
    if shape == "cylinder":
        if size.shape != (2,):
            raise ValueError(f"a cylinder obstacle needs size [r, length], got {size.tolist()}")
        return Cylinder(size[0], size[1])
    raise ValueError(f"obstacle shape must be one of {sorted(OBSTACLE_SHAPES)}, got {shape!r}")


def add_obstacle(plant: Any, config: ObstacleConfig) -> Any:
    """Register one obstacle (an ObstacleConfig: name, shape, size, xyz, rpy; world frame)
    on the world body, collision and visual; returns its collision GeometryId."""
    shape = _obstacle_shape(config.shape, config.size)
    xyz = check_finite_array("obstacle xyz", config.xyz, (3,))
    rpy = check_finite_array("obstacle rpy", config.rpy, (3,))
    X = RigidTransform(RollPitchYaw(rpy), xyz)
    world = plant.world_body()
    gid = plant.RegisterCollisionGeometry(world, X, shape, config.name, _FRICTION)
    plant.RegisterVisualGeometry(world, X, shape, f"{config.name}_visual", OBSTACLE_RGBA)
    return gid


def arm_geometry_ids(plant: Any, model_instance: Any) -> tuple[Any, ...]:
    """GeometryIds of every collision geometry on the bodies of ``model_instance``."""
    ids = []
    for body_index in plant.GetBodyIndices(model_instance):
        ids.extend(plant.GetCollisionGeometriesForBody(plant.get_body(body_index)))
    return tuple(ids)


def arm_link_of_geometry(
    plant: Any, model_instance: Any, arm: SnakeArm | SerialChain
) -> dict[Any, int]:
    """{GeometryId: link index k} for the collision geometries on the bodies ``link_k``
    (of a SerialChain: on the bodies of segment k, :func:`drake_snake.model.segment_bodies`)."""
    from drake_snake.model import link_names, segment_bodies

    out = {}
    if isinstance(arm, SerialChain):
        for k, bodies in enumerate(segment_bodies(plant, model_instance, arm)):
            for body in bodies:
                for gid in plant.GetCollisionGeometriesForBody(body):
                    out[gid] = k
        return out
    for k, name in enumerate(link_names(arm)):
        body = plant.GetBodyByName(name, model_instance)
        for gid in plant.GetCollisionGeometriesForBody(body):
            out[gid] = k
    return out


def add_scene(
    plant: Any,
    arm: SnakeArm | SerialChain,
    pipe: Pipe | None = None,
    obstacles: Iterable[ObstacleConfig] = (),
    model_name: str = "snake_arm",
    pieces: int = WALL_PIECES,
    thickness: float = WALL_THICKNESS,
    pipe_wall: str = "fine",
    arm_model: Any = None,
) -> SceneRecord:
    """Add the arm (welded at ``arm.X_WB``), the pipe wall and the obstacles to ``plant``.

    ``arm_model=(model, root, X_W_root)`` adds that robot model instead of generating
    the SnakeArm's (:func:`drake_snake.model.add_arm_model`); ``arm`` is then the arm
    read from it (:func:`drake_snake.model.read_arm`), which places the pipe.

    ``plant`` must be registered with a SceneGraph and not yet finalized.
    ``pipe_wall``: "fine" registers the wall's fine pieces (what clearance is measured
    against), "contact" the coarse contact ring within the arm's reach instead (see
    the module docstring; for an arm with a base feed, within its reach of every base
    position of the feed's stroke); the tube mesh is the illustration either way. Returns a
    :class:`SceneRecord`.
    """
    if arm_model is None and not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
    if not plant.geometry_source_is_registered():
        raise ValueError("plant must be registered with a SceneGraph (AddMultibodyPlant)")
    if pipe_wall not in ("fine", "contact"):
        raise ValueError(f"pipe_wall must be 'fine' or 'contact', got {pipe_wall!r}")
    if arm_model is None:
        instance = add_arm(plant, cast(SnakeArm, arm), model_name=model_name, weld=True)
    else:
        from drake_snake.model import add_arm_model

        instance = add_arm_model(plant, *arm_model)
    pipe_ids = contact_ids = ()
    if pipe is not None and pipe_wall == "fine":
        pipe_ids = add_pipe(plant, pipe, arm.X_WB, pieces, thickness)
    elif pipe is not None:
        # everywhere the arm can touch: within its length and radius of the base,
        # wherever the feed puts it
        reach = arm.length + float(np.max(arm.link_radii))
        contact_ids = add_pipe_contact_ring(plant, pipe, arm.X_WB, reach, feed_range=arm.feed_range)
        add_pipe_illustration(plant, pipe, arm.X_WB)
    names = tuple(o.name for o in obstacles)
    if len(set(names)) != len(names):
        raise ValueError(f"obstacle names must be unique, got {list(names)}")
    obstacle_ids = tuple(add_obstacle(plant, o) for o in obstacles)
    return SceneRecord(
        arm_instance=instance,
        arm_geometry_ids=arm_geometry_ids(plant, instance),
        pipe_geometry_ids=pipe_ids + contact_ids,
        obstacle_geometry_ids=obstacle_ids,
        obstacle_names=names,
        pipe_contact_geometry_ids=contact_ids,
    )


class EnvironmentPair(NamedTuple):
    """One arm-to-environment pair of SceneGraph's signed-distance query (world frame)."""

    other_id: object  # GeometryId of the non-arm geometry
    distance: float  # signed distance (m), < 0 in penetration
    p_WC: object  # witness point on the other geometry, (3,), or None
    nhat_W: object  # unit normal from the other geometry toward the arm, (3,), or None
    arm_id: object  # GeometryId of the arm's geometry


def _segment_bound(shape):
    """(half length of a core segment along the frame's z, radius) of a capsule that
    contains ``shape``; None for shapes without a bound here (always queried)."""
    if isinstance(shape, (Capsule, Cylinder)):
        return 0.5 * shape.length(), shape.radius()
    if isinstance(shape, Sphere):
        return 0.0, shape.radius()
    h = _box_bound(shape)
    return None if h is None else (0.0, float(np.linalg.norm(h)))


def _box_bound(shape):
    """Half sizes (3,) of a box about the frame's origin, aligned with its axes, that
    contains ``shape``; None for shapes without a bound here."""
    if isinstance(shape, Box):
        return 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
    if isinstance(shape, Sphere):
        return np.full(3, shape.radius())
    if isinstance(shape, (Capsule, Cylinder)):
        r = shape.radius()
        extra = r if isinstance(shape, Capsule) else 0.0
        return np.array([r, r, 0.5 * shape.length() + extra])
    if isinstance(shape, Ellipsoid):
        return np.array([shape.a(), shape.b(), shape.c()])
    return None


@jit
def _point_box_distance(x, y, z, hx, hy, hz):
    dx = max(abs(x) - hx, 0.0)
    dy = max(abs(y) - hy, 0.0)
    dz = max(abs(z) - hz, 0.0)
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@jit
def _golden_distance(ax, ay, az, bx, by, bz, hx, hy, hz):
    """The distance of the segment (a, b) to the box of half sizes h about the origin
    (the segment in the box's frame), by golden section until the bracket's span
    along the segment is within CANDIDATE_SLACK: it exceeds the minimum by at most
    half the slack (the distance is 1-Lipschitz along the segment)."""
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    seg = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    lo, hi = 0.0, 1.0
    for _ in range(GOLDEN_ITERATIONS):
        if (hi - lo) * seg <= CANDIDATE_SLACK:
            break
        t1 = hi - g * (hi - lo)
        t2 = lo + g * (hi - lo)
        f1 = _point_box_distance(
            ax + t1 * (bx - ax), ay + t1 * (by - ay), az + t1 * (bz - az), hx, hy, hz
        )
        f2 = _point_box_distance(
            ax + t2 * (bx - ax), ay + t2 * (by - ay), az + t2 * (bz - az), hx, hy, hz
        )
        if f1 <= f2:
            hi = t2
        else:
            lo = t1
    t = 0.5 * (lo + hi)
    return _point_box_distance(
        ax + t * (bx - ax), ay + t * (by - ay), az + t * (bz - az), hx, hy, hz
    )


@jit
def _deep_bound(ax, ay, az, bx, by, bz, hx, hy, hz, r):
    """The bound of a capsule whose core segment may enter the box: minus the two
    shapes' widths along the box's thinnest axis (the deepest it can then penetrate),
    less CANDIDATE_SLACK."""
    if hx <= hy and hx <= hz:
        width = 2.0 * hx + abs(bx - ax)
    elif hy <= hz:
        width = 2.0 * hy + abs(by - ay)
    else:
        width = 2.0 * hz + abs(bz - az)
    return -width - 2.0 * r - CANDIDATE_SLACK


@jit
def _near_pairs(
    A, B, r_arm, R, p, h, allowed, max_distance, rows, cols, bounds, lazy, arm_exact, exact,
    ends, cheap,
):  # fmt: skip
    """The pairs (capsule i: segment A[i] B[i], radius r_arm[i]; the shape inside box
    j: pose R[j], p[j], half sizes h[j]) that may lie within max_distance +
    CANDIDATE_SLACK, in row-major order: returns their count n and writes rows[:n],
    cols[:n] and bounds[:n], a lower bound of each pair's distance: the segment's
    distance to the box (a convex function along the segment, minimised by golden
    section) less the radius, less CANDIDATE_SLACK; a segment that may enter the
    box gets :func:`_deep_bound`. Unbounded shapes (inf sizes) get -inf (always
    asked). A pair whose bounding spheres (the segment's middle and half length plus
    the radius; the box's centre and half diagonal) are farther apart than that is
    left out first.

    The pairs of the boxes j with ``lazy[j]`` (those of which only the nearest is
    asked about) come after the others, and only those that can be the nearest: a
    first bound from the separation along the box's axes (no larger than the
    golden-section bound) is kept for each (in ``ends`` and ``cheap``), and the
    pairs whose first bound exceeds an upper bound of the nearest one's distance (the
    distance of the segment's middle to a box that is the shape, ``exact[j]``, less
    the radius of a capsule or sphere, ``arm_exact[i]``, where that is within
    max_distance), by more than CANDIDATE_SLACK, are left out before their golden
    section: a pair asked about in the order of the bounds until one exceeds the
    smallest distance found could not be one of them."""
    n = 0
    m = 0  # lazy pairs, their first bounds in cheap[:m]
    upper = math.inf
    for i in range(A.shape[0]):
        mx = 0.5 * (A[i, 0] + B[i, 0])
        my = 0.5 * (A[i, 1] + B[i, 1])
        mz = 0.5 * (A[i, 2] + B[i, 2])
        half = 0.5 * math.sqrt(
            (B[i, 0] - A[i, 0]) ** 2 + (B[i, 1] - A[i, 1]) ** 2 + (B[i, 2] - A[i, 2]) ** 2
        )
        for j in range(p.shape[0]):
            if not allowed[i, j]:
                continue
            hx, hy, hz = h[j, 0], h[j, 1], h[j, 2]
            if not (math.isfinite(hx + hy + hz) and math.isfinite(r_arm[i])):
                if lazy[j]:
                    ends[m, 0], ends[m, 1], cheap[m] = i, j, -math.inf
                    m += 1
                else:
                    rows[n], cols[n], bounds[n] = i, j, -math.inf
                    n += 1
                continue
            # bounding spheres: their gap bounds the distance from below
            far = (
                max_distance + r_arm[i] + CANDIDATE_SLACK + half
                + math.sqrt(hx * hx + hy * hy + hz * hz)
            )  # fmt: skip
            dx, dy, dz = mx - p[j, 0], my - p[j, 1], mz - p[j, 2]
            if dx * dx + dy * dy + dz * dz > far * far:
                continue
            # the end points in the box's frame
            ax = ay = az = bx = by = bz = 0.0
            for k in range(3):
                da = A[i, k] - p[j, k]
                db = B[i, k] - p[j, k]
                ax += R[j, k, 0] * da
                ay += R[j, k, 1] * da
                az += R[j, k, 2] * da
                bx += R[j, k, 0] * db
                by += R[j, k, 1] * db
                bz += R[j, k, 2] * db
            reach = max_distance + r_arm[i] + CANDIDATE_SLACK
            # separation along the box's axes: a lower bound of the distance
            sx = max(min(ax, bx) - hx, -hx - max(ax, bx))
            sy = max(min(ay, by) - hy, -hy - max(ay, by))
            sz = max(min(az, bz) - hz, -hz - max(az, bz))
            if sx > reach or sy > reach or sz > reach:
                continue
            if lazy[j]:
                sep = max(sx, sy, sz, 0.0)
                if sep <= 0.5 * CANDIDATE_SLACK:
                    b0 = _deep_bound(ax, ay, az, bx, by, bz, hx, hy, hz, r_arm[i])
                else:
                    b0 = sep - r_arm[i] - CANDIDATE_SLACK
                if exact[j] and arm_exact[i]:
                    u = (
                        _point_box_distance(
                            0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz), hx, hy, hz
                        )
                        - r_arm[i]
                    )
                    if u <= max_distance and u < upper:
                        upper = u
                ends[m, 0], ends[m, 1], cheap[m] = i, j, b0
                m += 1
                continue
            d = _golden_distance(ax, ay, az, bx, by, bz, hx, hy, hz)
            if d > reach:
                continue
            bound = d - r_arm[i] - CANDIDATE_SLACK
            if d <= 0.5 * CANDIDATE_SLACK:
                bound = _deep_bound(ax, ay, az, bx, by, bz, hx, hy, hz, r_arm[i])
            rows[n], cols[n], bounds[n] = i, j, bound
            n += 1
    for k in range(m):
        i, j = ends[k, 0], ends[k, 1]
        if cheap[k] > upper + CANDIDATE_SLACK:
            continue
        if cheap[k] == -math.inf:
            rows[n], cols[n], bounds[n] = i, j, -math.inf
            n += 1
            continue
        hx, hy, hz = h[j, 0], h[j, 1], h[j, 2]
        ax = ay = az = bx = by = bz = 0.0
        for c in range(3):
            da = A[i, c] - p[j, c]
            db = B[i, c] - p[j, c]
            ax += R[j, c, 0] * da
            ay += R[j, c, 1] * da
            az += R[j, c, 2] * da
            bx += R[j, c, 0] * db
            by += R[j, c, 1] * db
            bz += R[j, c, 2] * db
        d = _golden_distance(ax, ay, az, bx, by, bz, hx, hy, hz)
        if d > max_distance + r_arm[i] + CANDIDATE_SLACK:
            continue
        bound = d - r_arm[i] - CANDIDATE_SLACK
        if d <= 0.5 * CANDIDATE_SLACK:
            bound = _deep_bound(ax, ay, az, bx, by, bz, hx, hy, hz, r_arm[i])
        rows[n], cols[n], bounds[n] = i, j, bound
        n += 1
    return n


class EnvironmentQuery:
    """SceneGraph's signed-distance pairs between the arm and every other proximity
    geometry, within a distance, asked pair by pair for the pairs that can be that
    close: a capsule about each arm geometry against a box about each other geometry,
    whose separation along any of the box's axes bounds their distance from below.

    The result is SceneGraph's ``ComputeSignedDistancePairwiseClosestPoints`` on those
    pairs, except that pairs SceneGraph filters are skipped only when the other
    geometry is not in ``query_only`` (the query-only wall pieces, whose contact with
    the arm is filtered). The geometry index (shapes, anchored poses, filters) is
    rebuilt whenever SceneGraph's proximity geometry changes.
    """

    def __init__(self, arm_ids: Iterable[Any], query_only: Iterable[Any] = ()) -> None:
        self._arm_ids = frozenset(arm_ids)
        self._query_only = frozenset(query_only)
        self._version = None
        self._count = -1

    def _index(self, query_object):
        inspector = query_object.inspector()
        version = inspector.geometry_version()
        count = inspector.num_geometries()
        if (
            self._version is not None
            and count == self._count
            and self._version.IsSameAs(version, Role.kProximity)
        ):
            return
        # in id order, so that the pairs (and the solver's rows) come in a fixed order
        ids = sorted(inspector.GetAllGeometryIds(Role.kProximity), key=lambda g: g.get_value())
        arm = [g for g in ids if g in self._arm_ids]
        env = [g for g in ids if g not in self._arm_ids]
        self._arm = arm
        self._env = env
        self._arm_half = np.zeros(len(arm))
        self._arm_r = np.full(len(arm), np.inf)
        # whether the shape is its bounding capsule (a ball about its middle lies inside)
        self._arm_exact = np.zeros(len(arm), dtype=bool)
        for i, g in enumerate(arm):
            shape = inspector.GetShape(g)
            b = _segment_bound(shape)
            if b is not None:
                self._arm_half[i], self._arm_r[i] = b
            self._arm_exact[i] = isinstance(shape, (Capsule, Sphere))
        world = inspector.world_frame_id()
        self._env_h = np.full((len(env), 3), np.inf)
        self._env_R = np.tile(np.eye(3), (len(env), 1, 1))
        self._env_p = np.zeros((len(env), 3))
        self._env_dynamic = []
        # whether the shape is its bounding box
        self._env_exact = np.zeros(len(env), dtype=bool)
        for j, g in enumerate(env):
            shape = inspector.GetShape(g)
            h = _box_bound(shape)
            if h is not None:
                self._env_h[j] = h
            self._env_exact[j] = isinstance(shape, Box)
            if inspector.GetFrameId(g) == world:
                X = query_object.GetPoseInWorld(g)
                self._env_R[j] = X.rotation().matrix()
                self._env_p[j] = X.translation()
            else:
                self._env_dynamic.append(j)
        allowed = np.ones((len(arm), len(env)), dtype=bool)
        for i, a in enumerate(arm):
            for j, g in enumerate(env):
                if g not in self._query_only and inspector.CollisionFiltered(a, g):
                    allowed[i, j] = False
        self._allowed = allowed
        self._rows = np.zeros(allowed.size, dtype=np.int64)
        self._cols = np.zeros(allowed.size, dtype=np.int64)
        self._bounds = np.zeros(allowed.size)
        self._ends = np.zeros((allowed.size, 2), dtype=np.int64)
        self._cheap = np.zeros(allowed.size)
        self._no_lazy = np.zeros(len(env), dtype=bool)
        self._version = version
        self._count = count
        self._member_set = None

    def candidates(self, query_object: Any, max_distance: float) -> list[tuple[Any, Any, float]]:
        """(arm_id, other_id, lower bound of their distance) for the pairs that may lie
        within ``max_distance``."""
        rows, cols, bounds = self._candidate_arrays(query_object, max_distance)
        arm, env = self._arm, self._env
        return [
            (arm[i], env[j], b)
            for i, j, b in zip(rows.tolist(), cols.tolist(), bounds.tolist(), strict=True)
        ]

    def _candidate_arrays(self, query_object, max_distance, nearest=frozenset()):
        """The candidate pairs as (rows, cols, bounds): indices into the arm's and the
        environment's geometries (in id order) and the lower bounds of their distances;
        of the pairs with a geometry in ``nearest``, only those that can be the nearest
        of them (after the others, see :func:`_near_pairs`)."""
        self._index(query_object)
        if not self._arm or not self._env:
            return self._rows[:0], self._cols[:0], self._bounds[:0]
        for j in self._env_dynamic:
            X = query_object.GetPoseInWorld(self._env[j])
            self._env_R[j] = X.rotation().matrix()
            self._env_p[j] = X.translation()
        # each core segment: the frame's origin -+ half its length along the frame's z
        X = np.array([query_object.GetPoseInWorld(g).GetAsMatrix34() for g in self._arm])
        half_z = self._arm_half[:, None] * X[:, :, 2]
        A = X[:, :, 3] - half_z
        B = X[:, :, 3] + half_z
        n = _near_pairs(
            A,
            B,
            self._arm_r,
            self._env_R,
            self._env_p,
            self._env_h,
            self._allowed,
            float(max_distance),
            self._rows,
            self._cols,
            self._bounds,
            self._members(nearest) if nearest else self._no_lazy,
            self._arm_exact,
            self._env_exact,
            self._ends,
            self._cheap,
        )
        return self._rows[:n], self._cols[:n], self._bounds[:n]

    def _members(self, ids):
        """Whether each environment geometry (in id order) is in ``ids`` (kept for the
        last set asked about, until the geometry index is rebuilt)."""
        if self._member_set is not ids:
            self._member_set = ids
            self._member_mask = np.array([g in ids for g in self._env], dtype=bool)
        return self._member_mask

    def pairs(
        self,
        query_object: Any,
        max_distance: float,
        distance_only: Collection[Any] = frozenset(),
        nearest_only: bool = False,
    ) -> list[EnvironmentPair]:
        """:class:`EnvironmentPair` list as :func:`environment_pairs` returns it.

        With ``nearest_only``, of the pairs with a geometry in ``distance_only`` only
        those that can be the nearest are asked about: in the order of their lower
        bounds, until the next bound exceeds the smallest distance SceneGraph has
        reported (so the minimum over them is still SceneGraph's, exactly)."""
        if not math.isfinite(max_distance) or max_distance < 0.0:
            raise ValueError(f"max_distance must be finite and >= 0, got {max_distance!r}")
        out: list[EnvironmentPair] = []
        rows, cols, bounds = self._candidate_arrays(
            query_object, max_distance, distance_only if nearest_only else frozenset()
        )
        if not rows.size:
            return out
        arm, env = self._arm, self._env
        if nearest_only:
            later = self._members(distance_only)[cols]
            now = np.flatnonzero(~later)
            later = np.flatnonzero(later)
        else:
            now, later = np.arange(rows.size), rows[:0]
        for k in now.tolist():
            self._ask(query_object, arm[rows[k]], env[cols[k]], max_distance, distance_only, out)
        best = math.inf
        # in the order of their bounds (ties in candidate order)
        for k in later[np.argsort(bounds[later], kind="stable")].tolist():
            if bounds[k] > best:
                break
            e = self._ask(
                query_object, arm[rows[k]], env[cols[k]], max_distance, distance_only, out
            )
            if e is not None:
                best = min(best, e.distance)
        return out

    @staticmethod
    def _ask(query_object, arm, other, max_distance, distance_only, out):
        pair = query_object.ComputeSignedDistancePairClosestPoints(arm, other)
        distance = float(pair.distance)
        if distance > max_distance:
            return None
        if other in distance_only:
            e = EnvironmentPair(other, distance, None, None, arm)
        else:
            if pair.id_A == arm:
                p_OC, nhat_W = pair.p_BCb, np.asarray(pair.nhat_BA_W)
            else:
                p_OC, nhat_W = pair.p_ACa, -np.asarray(pair.nhat_BA_W)
            p_WC = query_object.GetPoseInWorld(other) @ np.asarray(p_OC)
            e = EnvironmentPair(other, distance, p_WC, nhat_W, arm)
        out.append(e)
        return e


def environment_pairs(
    query_object: Any,
    arm_ids: Iterable[Any],
    max_distance: float,
    distance_only: Collection[Any] = frozenset(),
    query_only: Iterable[Any] = (),
) -> list[EnvironmentPair]:
    """SceneGraph's signed-distance pairs between the arm and everything else.

    Returns a list of :class:`EnvironmentPair`: the witness point on the non-arm
    geometry in world and the unit normal pointing from it toward the arm
    (SceneGraph's ``nhat_BA_W`` points from B toward A: kept when the arm is A,
    negated when the arm is B). Pairs within the arm are skipped, and so are pairs
    SceneGraph filters unless the other geometry is in ``query_only``. For geometries
    in ``distance_only`` the witness point and normal are None (they cost a pose
    look-up each). See :class:`EnvironmentQuery` (which keeps its geometry index
    between calls).
    """
    return EnvironmentQuery(arm_ids, query_only).pairs(query_object, max_distance, distance_only)


def clearances_from_query(
    query_object: Any,
    arm_ids: Iterable[Any],
    groups: Mapping[str, Iterable[Any]],
    max_distance: float = 1.0,
) -> dict[str, float]:
    """{name: minimum signed distance (m) between the arm and the geometry ids of that
    group}, from one SceneGraph query; +inf for a group with nothing within
    ``max_distance``. The groups' geometries are measured whatever SceneGraph's
    collision filters say."""
    if not math.isfinite(max_distance) or max_distance < 0.0:
        raise ValueError(f"max_distance must be finite and >= 0, got {max_distance!r}")
    sets = {name: frozenset(ids) for name, ids in groups.items()}
    out = dict.fromkeys(sets, math.inf)
    if not any(sets.values()):
        return out
    every = frozenset().union(*sets.values())
    for e in EnvironmentQuery(arm_ids, every).pairs(query_object, max_distance, every):
        for name, ids in sets.items():
            if e.other_id in ids and e.distance < out[name]:
                out[name] = e.distance
    return out


def clearance_from_query(
    query_object: Any,
    arm_ids: Iterable[Any],
    among: Iterable[Any] | None = None,
    max_distance: float = 1.0,
) -> float:
    """Minimum signed distance (m) between the arm and the geometries ``among`` (all
    non-arm geometries SceneGraph does not filter, when None); +inf when none is
    within ``max_distance``. The geometries ``among`` are measured whatever
    SceneGraph's collision filters say."""
    if not math.isfinite(max_distance) or max_distance < 0.0:
        raise ValueError(f"max_distance must be finite and >= 0, got {max_distance!r}")
    among = None if among is None else frozenset(among)
    query = EnvironmentQuery(arm_ids, () if among is None else among)
    every = frozenset() if among is None else among
    best = math.inf
    for e in query.pairs(query_object, max_distance, distance_only=every):
        if (among is None or e.other_id in among) and e.distance < best:
            best = e.distance
    return best
