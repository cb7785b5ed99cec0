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
of slack, at a fraction of the contact cost. What SceneGraph then reports about
this geometry (the signed distances of the arm to the wall and the obstacles) is
:mod:`drake_snake.environment`'s.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from pydrake.common import MemoryFile
from pydrake.geometry import Box, Cylinder, InMemoryMesh, Mesh, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import CoulombFriction

from drake_snake.arm import SnakeArm, check_finite_array
from drake_snake.chain import SerialChain
from drake_snake.model import add_arm
from drake_snake.scenario import OBSTACLE_SHAPES

if TYPE_CHECKING:
    from drake_snake.pipe import Pipe
    from drake_snake.scenario import ObstacleConfig

__all__ = [
    "SceneRecord",
    "add_obstacle",
    "add_pipe",
    "add_scene",
    "arm_geometry_ids",
    "arm_link_of_geometry",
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


def _perpendicular(t: np.ndarray) -> np.ndarray:
    trial = np.array([0.0, 0.0, 1.0]) if abs(t[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e = trial - np.dot(trial, t) * t
    return e / np.linalg.norm(e)


def _segment_frames(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def _miters(t: np.ndarray) -> np.ndarray:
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


def _check_vertices(vertices: Any, radius: float) -> np.ndarray:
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


def _obj_text(points: np.ndarray, faces: np.ndarray) -> str:
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in points]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


def _to_world(V_B: np.ndarray, X_WB: Any) -> np.ndarray:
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


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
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


def _obstacle_shape(shape: str, size: Any) -> Any:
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
