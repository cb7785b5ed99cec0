"""A seeded gauntlet of pipes for Alg. 4 (§4.2, §5.3-5.4): elbows, S-bends, double bends,
helices and straight pipes with a roll sweep, each with a tool path along its centerline.

numpy only (pydrake only to read a corpus model). :func:`generate` is deterministic in
its seed and serves the paper's arm or any :class:`drake_snake.SerialChain`;
:func:`load_certified` reads a certified set (waypoints whose feasibility an independent
Drake IK found, see ``benchmarks/gauntlet_certify.py``): the paper arm's, or a corpus
chain's (:func:`certified_path`); :func:`evaluate` runs :func:`drake_snake.track` over
it; :func:`dense_clearance` measures a configuration's clearance by dense sampling of
the body polyline against the centerline polyline, independently of the solver's own
measure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drake_snake.arm import SnakeArm
from drake_snake.chain import SerialChain
from drake_snake.pipe import Pipe, transported_frames
from drake_snake.rotation import rot_x

__all__ = [
    "CERTIFIED_PATH",
    "DEFAULT_COUNT",
    "DEFAULT_SEED",
    "FAMILIES",
    "GauntletPipe",
    "certified_path",
    "corpus_chain",
    "corpus_plant",
    "dense_clearance",
    "evaluate",
    "fit_points",
    "generate",
    "load_certified",
]

FAMILIES = ("elbow", "s_bend", "double_bend", "helix", "straight_roll")
DEFAULT_SEED = 20241
DEFAULT_COUNT = 100
#: waypoints per path and their spacing along the centerline (m)
WAYPOINTS = 12
SPACING = 0.005
#: the roll sweep of the straight family: at most this many rad per waypoint
MAX_ROLL_STEP = math.radians(1.6)
CERTIFIED_PATH = Path(__file__).with_name("data") / "gauntlet.npz"


def certified_path(model=None):
    """Where the certified set of ``model`` lives: the paper arm's (None) or a corpus
    model's, ``drake_snake/data/gauntlet_<file stem>.npz``."""
    if model is None:
        return CERTIFIED_PATH
    return CERTIFIED_PATH.with_name(f"gauntlet_{Path(str(model)).stem}.npz")


def corpus_chain(model):
    """The :class:`drake_snake.SerialChain` of the corpus model ``model`` (a file in
    models/corpus/, e.g. "alternating_snake_20.urdf"), its root welded at the world
    origin, link radii from its collision geometry."""
    from drake_snake.model import chain_from_plant

    plant, scene_graph, instance = corpus_plant(model)
    return chain_from_plant(plant, instance, scene_graph=scene_graph)


def corpus_plant(model):
    """(plant, scene_graph, instance): the corpus model ``model`` in a finalized
    continuous MultibodyPlant, its root body (``base``) welded at the world origin."""
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.resources import PACKAGE_NAME, add_package, models_dir

    if not isinstance(model, str) or not (models_dir() / "corpus" / model).is_file():
        raise ValueError(f"model must name a file in models/corpus/, got {model!r}")
    plant = MultibodyPlant(time_step=0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url=f"package://{PACKAGE_NAME}/corpus/{model}")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.Finalize()
    return plant, scene_graph, instance


@dataclass(frozen=True)
class GauntletPipe:
    """One gauntlet pipe in the arm's base frame B and the tool path along it.

    ``centerline`` (k, 3) with bore ``radius`` and corner arcs of ``blend_radius``;
    waypoint i is at arc length ``s[i]`` on the centerline, its x axis along the
    tangent, y transported without twist from the mouth and then rolled by ``roll[i]``.
    """

    index: int
    family: str
    centerline: np.ndarray
    radius: float
    blend_radius: float
    s: np.ndarray
    roll: np.ndarray

    @property
    def name(self) -> str:
        return f"{self.index:03d}_{self.family}"

    def pipe(self) -> Pipe:
        return Pipe(self.centerline, self.radius, self.blend_radius)

    def targets(self, pipe: Pipe | None = None) -> np.ndarray:
        """The tool poses X_BT (N, 4, 4)."""
        pipe = self.pipe() if pipe is None else pipe
        R = _transported(pipe, self.s)
        X = np.tile(np.eye(4), (len(self.s), 1, 1))
        for i, (si, ri) in enumerate(zip(self.s, self.roll, strict=True)):
            X[i, :3, 3] = pipe.point_at(si)[0]
            c, sn = math.cos(ri), math.sin(ri)
            X[i, :3, :3] = R[i] @ np.array([[1.0, 0.0, 0.0], [0.0, c, -sn], [0.0, sn, c]])
        return X


# ---------------------------------------------------------------------- generator
def generate(
    count: int = DEFAULT_COUNT,
    seed: int = DEFAULT_SEED,
    arm_length: float | None = None,
    arm: SnakeArm | None = None,
) -> list[GauntletPipe]:
    """``count`` pipes, the families in turn, from ``np.random.default_rng(seed)``; the
    rng is drawn in sequence, so pipe i does not depend on ``count`` (a larger count
    extends the set). The pipes and paths are made for ``arm`` (None: the paper's,
    :meth:`SnakeArm.paper`; or any :class:`drake_snake.SerialChain`): the path's depth
    is where that arm laid along the pipe reaches, its roll that arm's natural roll
    there; ``arm_length`` (m, None: the arm's length) sets how deep the bends lie. The
    centerlines depend on ``arm_length`` only (an arm of the paper arm's length gets the
    paper arm's pipes, with its own paths). The bore radii (80-160 mm) do not scale with
    the arm."""
    if isinstance(count, bool) or int(count) != count or count < 1:
        raise ValueError(f"count must be a positive integer, got {count!r}")
    if arm is not None and not isinstance(arm, (SnakeArm, SerialChain)):
        raise ValueError(f"arm must be a SnakeArm, a SerialChain or None, got {type(arm).__name__}")
    if isinstance(arm, SerialChain) and arm.has_feed:
        raise ValueError("arm must have no base feed (the gauntlet's base is fixed)")
    if arm_length is None:
        arm_length = 2.0 if arm is None else arm.length  # the paper's arm: 10 x 0.2 m
    rng = np.random.default_rng(seed)
    L = float(arm_length)
    return [_one(i, FAMILIES[i % len(FAMILIES)], rng, L, arm) for i in range(count)]


def _one(index, family, rng, L, arm=None):
    radius = float(rng.uniform(0.08, 0.16))
    bend = float(rng.uniform(0.3, 1.0))
    d = float(rng.uniform(0.2, 1.2))  # the mouth's distance from the base
    slack = float(rng.uniform(0.0, 0.05))
    n = WAYPOINTS
    # the mouth: direction within 35 deg of the base's x axis; the pipe's axis within
    # 20 deg of that direction; the bends' plane turned at random about the axis
    u = _cone(rng, math.radians(35.0), np.array([1.0, 0.0, 0.0]))
    axis = _cone(rng, math.radians(20.0), u)
    s_est = L - _hermite_length(d * u, axis)  # about how deep the tip can go
    if family == "elbow":
        lead = float(rng.uniform(0.05, max(0.06, s_est - 0.15)))
        turn = float(rng.uniform(math.radians(45), math.radians(90)))
        local = _bends(lead, [(turn, 0.0)], bend, tail=1.0)
    elif family == "s_bend":
        lead = float(rng.uniform(0.05, max(0.06, s_est - 0.4)))
        turn = float(rng.uniform(math.radians(20), math.radians(45)))
        mid = float(rng.uniform(0.0, 0.2))
        local = _bends(lead, [(turn, 0.0), (-turn, 0.0)], bend, tail=1.0, mid=mid)
    elif family == "double_bend":
        lead = float(rng.uniform(0.05, max(0.06, s_est - 0.5)))
        t1 = float(rng.uniform(math.radians(30), math.radians(60)))
        t2 = float(rng.uniform(math.radians(30), math.radians(60)))
        plane = float(rng.uniform(math.radians(60), math.radians(120)))
        mid = float(rng.uniform(0.05, 0.25))
        local = _bends(lead, [(t1, 0.0), (t2, plane)], bend, tail=1.0, mid=mid)
    elif family == "helix":
        lead = float(rng.uniform(0.05, max(0.06, s_est - 0.3)))
        local, bend = _helix(lead, bend, float(rng.uniform(0.3, 0.8)), rng)
    elif family == "straight_roll":
        local = np.array([[0.0, 0.0, 0.0], [s_est + 0.5, 0.0, 0.0]])
        bend = 0.0
    else:  # pragma: no cover - FAMILIES is closed
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    R = _frame_with_x(axis, rng) @ rot_x(float(rng.uniform(-math.pi, math.pi)))
    centerline = local @ R.T + d * u
    pipe = Pipe(centerline, radius, bend)
    # the roll: the arm laid along the centerline has a natural roll at its tip (a
    # Hooke chain turns its roll only by winding, §3.2); the path's roll is that plus
    # a small offset, or for the straight family a sweep away from it
    arm = SnakeArm.paper() if arm is None else arm
    roll0, s_laid = natural_roll(pipe, arm)
    # the path's deepest point: where the laid-along arm's tip is, less some slack
    s_end = s_laid - slack
    s_start = s_end - SPACING * (n - 1)
    if family == "straight_roll":
        sweep = float(rng.uniform(math.radians(10), MAX_ROLL_STEP * (n - 1)))
        sweep *= 1.0 if rng.uniform() < 0.5 else -1.0
        roll = roll0 + np.linspace(0.0, sweep, n)
    else:
        roll = np.full(n, roll0 + float(rng.uniform(-1.0, 1.0) * math.radians(10.0)))
    s = np.linspace(s_start, s_end, n)
    if rng.uniform() < 0.5:  # half of the paths are travelled outwards
        s, roll = s[::-1].copy(), roll[::-1].copy()
    return GauntletPipe(index, family, centerline, radius, bend, s, roll)


def hermite(p1: Any, t1: Any, samples: int = 400) -> np.ndarray:
    """The cubic Hermite curve from the base (along its x axis) to p1 (along t1), with
    tangent magnitudes |p1|: a smooth way for the arm to reach the mouth, (samples, 3)."""
    d = float(np.linalg.norm(p1))
    u = np.linspace(0.0, 1.0, samples)[:, None]
    h10, h01, h11 = u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
    return h10 * d * np.array([1.0, 0.0, 0.0]) + h01 * np.asarray(p1) + h11 * d * np.asarray(t1)


def _hermite_length(p1, t1):
    return float(np.sum(np.linalg.norm(np.diff(hermite(p1, t1), axis=0), axis=1)))


def laid_along(arm: SnakeArm | SerialChain, pipe: Pipe) -> np.ndarray:
    """Joint angles (within the limits) of ``arm`` laid from the base along the
    generator's way to the mouth and on along the centerline: its joint points on that
    curve, one link length apart (a SnakeArm's exactly, by Shape2angle; a SerialChain's
    nearest by :func:`fit_points`)."""
    p1, t1 = pipe.point_at(0.0)
    ss = np.linspace(0.0, pipe.length, 600)
    curve = np.vstack([hermite(p1, t1)[:-1]] + [pipe.point_at(si)[0][None, :] for si in ss])
    if isinstance(arm, SnakeArm):
        lengths, P0 = arm.link_lengths, np.zeros(3)
    else:
        lengths, P0 = arm.segment_lengths, arm.joint_points(np.zeros(arm.nq))[0]
    P = [P0]
    j = 1
    for a in lengths:
        while j < len(curve) - 1 and np.linalg.norm(curve[j] - P[-1]) < a:
            j += 1
        dv = curve[j] - P[-1]
        P.append(P[-1] + a * dv / np.linalg.norm(dv))
    if isinstance(arm, SnakeArm):
        return arm.clip(arm.angles_from_points(np.array(P), tol=1e-6))
    return fit_points(arm, np.array(P))


#: :func:`fit_points`' iterations and finite-difference step (rad)
FIT_ITERATIONS = 60
FIT_STEP = 1e-7


def fit_points(arm, P, q0=None):
    """Joint angles within the limits whose body polyline ``arm.joint_points(q)`` is
    nearest the points P (n+1, 3) in the least-squares sense: Levenberg-Marquardt on
    the finite-difference Jacobian, each step clipped to the limits, at most
    :data:`FIT_ITERATIONS` steps (from ``q0``, default zero)."""
    P = np.asarray(P, float)
    n = arm.nq
    if P.shape != (n + 1, 3) or not np.all(np.isfinite(P)):
        raise ValueError(f"P must be a finite ({n + 1}, 3) array, got shape {P.shape}")
    q = np.zeros(n) if q0 is None else arm.clip(np.asarray(q0, float))

    def residual(x):
        return (arm.joint_points(x)[1:] - P[1:]).ravel()

    r = residual(q)
    cost = float(r @ r)
    lam = 1e-3
    for _ in range(FIT_ITERATIONS):
        J = np.empty((r.size, n))
        for k in range(n):
            dq = q.copy()
            dq[k] += FIT_STEP
            J[:, k] = (residual(dq) - r) / FIT_STEP
        H, g = J.T @ J, J.T @ r
        improved = False
        for _ in range(10):
            step = np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-9), -g)
            qn = arm.clip(q + step)
            rn = residual(qn)
            cn = float(rn @ rn)
            if cn < cost:
                q, r, cost, improved = qn, rn, cn, True
                lam = max(lam / 3.0, 1e-9)
                break
            lam *= 10.0
        if not improved or cost < 1e-20:
            break
    return q


def natural_roll(pipe: Pipe, arm: SnakeArm) -> tuple[float, float]:
    """(roll, s): the roll (rad) of the laid-along arm's tool about the tangent, measured
    from the twist-free frame of :meth:`GauntletPipe.targets`, and the tip's arc length."""
    q = laid_along(arm, pipe)
    X = arm.fk(q)
    s_tip = float(pipe.closest_point(X[:3, 3])[1])
    R0 = _transported(pipe, np.array([max(s_tip, 1e-6)]))[0]
    y = R0.T @ X[:3, 1]
    return float(math.atan2(y[2], y[1])), s_tip


def _bends(lead, turns, blend, tail, mid=0.0):
    """A local polyline along +x: ``lead`` straight, then corners (turn, plane angle
    about the current direction) of arcs of radius ``blend``, ``mid`` straight between
    them, ``tail`` straight after; the vertices are the corners of the tangent lines."""
    pts = [np.zeros(3)]
    direction = np.array([1.0, 0.0, 0.0])
    normal = np.array([0.0, 1.0, 0.0])  # the bend's side
    p = np.zeros(3)
    prev_tan = 0.0
    for k, (turn, plane) in enumerate(turns):
        tan = blend * math.tan(0.5 * abs(turn))
        straight = lead if k == 0 else mid
        p = p + (prev_tan + straight + tan) * direction
        pts.append(p.copy())
        normal = _rotate(normal, direction, plane)
        side = math.copysign(1.0, turn)
        new_dir = math.cos(abs(turn)) * direction + side * math.sin(abs(turn)) * normal
        normal = _normalise(normal - np.dot(normal, new_dir) * new_dir)
        direction = _normalise(new_dir)
        prev_tan = tan
    pts.append(p + (prev_tan + tail) * direction)
    return np.array(pts)


def _helix(lead, bend, pitch_ratio, rng):
    """A lead-in along +x, then a helix whose curvature radius is about ``bend``
    (sampled as a polyline, corners rounded at 0.9 x that radius); (points, blend)."""
    # curvature radius rho = (r^2 + c^2) / r for helix radius r and rise c per rad
    c_over_r = pitch_ratio
    r = bend / (1.0 + c_over_r**2)
    c = c_over_r * r
    t = np.linspace(0.0, 1.6 * math.pi, 65)
    side = 1.0 if rng.uniform() < 0.5 else -1.0
    H = np.column_stack([c * t, r * np.sin(t), side * r * (1.0 - np.cos(t))])
    t0 = _normalise(H[1] - H[0])
    R = _frame_with_x(t0, None).T  # rotates t0 onto +x
    H = H @ R.T + np.array([lead, 0.0, 0.0])
    pts = np.vstack([np.zeros(3), H])
    return pts, 0.9 * bend


def _cone(rng, half_angle, axis):
    """A unit vector within ``half_angle`` of ``axis`` (uniform on the spherical cap)."""
    cos_t = rng.uniform(math.cos(half_angle), 1.0)
    phi = rng.uniform(-math.pi, math.pi)
    sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    F = _frame_with_x(axis, None)
    return F @ np.array([cos_t, sin_t * math.cos(phi), sin_t * math.sin(phi)])


def _frame_with_x(x, rng):
    x = _normalise(np.asarray(x, float))
    trial = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = _normalise(trial - np.dot(trial, x) * x)
    return np.column_stack([x, y, np.cross(x, y)])


def _rotate(v, k, angle):
    """v rotated by angle about unit k (Rodrigues)."""
    return (
        v * math.cos(angle)
        + np.cross(k, v) * math.sin(angle)
        + k * np.dot(k, v) * (1.0 - math.cos(angle))
    )


def _normalise(v):
    return v / np.linalg.norm(v)


def _transported(pipe, s):
    """Tangent frames along ``pipe`` at arc lengths s, carried without twist from the
    mouth (y starts as the base's y made normal to the entry direction), through
    stations 2 mm apart."""
    ss = np.asarray(s, float)
    return transported_frames(pipe, ss, [0.0, 1.0, 0.0], np.arange(0.0, ss.max(), 0.002))


# ---------------------------------------------------------------------- clearance
def dense_clearance(arm: Any, pipe: Pipe, q: Any, samples: int = 64) -> float:
    """Minimum clearance (m) of q's links to ``pipe``, by sampling every segment of the
    body polyline ``arm.joint_points(q)`` (of radius ``arm.link_radii``; any arm that
    has both: a SnakeArm, a SerialChain) at ``samples`` points (and where it crosses
    the entry plane) against the centerline polyline; only points past the entry plane
    count (+inf if none)."""
    P = arm.joint_points(q)
    t = np.linspace(0.0, 1.0, samples)
    A, B = P[:-1], P[1:]
    pts = A[:, None, :] + t[None, :, None] * (B - A)[:, None, :]  # (n, m, 3)
    e, nrm = pipe.entry_point, pipe.entry_normal
    hA, hB = (A - e) @ nrm, (B - e) @ nrm
    with np.errstate(divide="ignore", invalid="ignore"):
        tc = np.where((hA < 0) != (hB < 0), hA / (hA - hB), np.nan)
    cross = A + np.nan_to_num(tc)[:, None] * (B - A)
    allp = np.concatenate([pts, cross[:, None, :]], axis=1)
    h = (allp - e) @ nrm
    valid = h >= -1e-12
    valid[:, -1] &= ~np.isnan(tc)
    d = _polyline_distance(allp.reshape(-1, 3), pipe.vertices).reshape(allp.shape[:2])
    d = np.where(valid, d, -np.inf)
    worst = d.max(axis=1)
    per_link = pipe.radius - arm.link_radii - worst
    return float(per_link.min())


def _polyline_distance(X, V):
    """Distance of points X (m, 3) to the polyline V (k, 3)."""
    a, b = V[:-1], V[1:]
    ab = b - a
    L2 = np.sum(ab * ab, axis=1)
    out = np.full(X.shape[0], np.inf)
    chunk = max(1, 200000 // max(1, len(a)))
    for i in range(0, X.shape[0], chunk):
        x = X[i : i + chunk, None, :]
        u = np.clip(np.sum((x - a) * ab, axis=2) / L2, 0.0, 1.0)
        c = a + u[..., None] * ab
        out[i : i + chunk] = np.sqrt(np.min(np.sum((x - c) ** 2, axis=2), axis=1))
    return out


# ---------------------------------------------------------------------- certified set
def load_certified(path: str | Path | None = None, model: str | None = None) -> dict[str, Any]:
    """The certified gauntlet of the paper arm (``model`` None) or of a corpus model
    (``model``: its file, e.g. "alternating_snake_20.urdf"), from ``path`` (None:
    :func:`certified_path` of the model): a dict with ``arm`` (the SnakeArm or
    SerialChain it was certified for; a file certified for a corpus model names it),
    ``model``, ``pipes`` (the generated GauntletPipe list, regenerated for that arm
    from the stored seed and count) and, per mode ("pose", "pointing"),
    ``feasible`` (list of bool arrays, one per pipe) and ``q_minvar`` (the certified
    configuration of least Eq. 6 variance found, NaN where none; with ``polished``
    False the feasible configuration, not polished); ``margin`` the
    clearance they were certified
    with (m); ``done`` which pipes the certifier has been through (a run cut short
    leaves the rest uncertified, not infeasible). ValueError if the stored centerlines
    (or, where stored, the waypoints' arc lengths and rolls) differ from the
    generator's, or the file was certified for another model."""
    path = certified_path(model) if path is None else Path(path)
    if model is not None and not path.is_file():
        raise ValueError(f"no certified gauntlet for model {model!r} at {path}")
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    stored = str(data["model"]) if "model" in data else None
    if model is not None and stored != model:
        raise ValueError(f"certified data at {path} is for model {stored!r}, not {model!r}")
    arm = SnakeArm.paper() if stored is None else corpus_chain(stored)
    seed, count = int(data["seed"]), int(data["count"])
    pipes = generate(count, seed, arm=None if stored is None else arm)
    offsets = data["offsets"]
    for i, gp in enumerate(pipes):
        c = data["centerlines"][data["c_offsets"][i] : data["c_offsets"][i + 1]]
        if c.shape != gp.centerline.shape or not np.allclose(c, gp.centerline, atol=1e-9):
            raise ValueError(f"certified data at {path} does not match pipe {gp.name}")
        for key in ("s", "roll"):
            v = data[key][offsets[i] : offsets[i + 1]] if key in data else None
            g = getattr(gp, key)
            if v is not None and (v.shape != g.shape or not np.allclose(v, g, atol=1e-9)):
                raise ValueError(f"certified data at {path} does not match pipe {gp.name}")
    done = data["done"].astype(bool) if "done" in data else np.ones(count, bool)
    out = {
        "arm": arm,
        "model": stored,
        # False: q_minvar is the certifier's feasible q, not polished towards Eq. 6
        "polished": bool(data["polished"]) if "polished" in data else True,
        "pipes": pipes,
        "margin": float(data["margin"]),
        "seed": seed,
        "count": count,
        "done": done,
    }
    for mode in ("pose", "pointing"):
        feas = data[f"{mode}_feasible"].astype(bool)
        qv = data[f"{mode}_q_minvar"]
        out[mode] = {
            "feasible": [feas[offsets[i] : offsets[i + 1]] for i in range(count)],
            "q_minvar": [qv[offsets[i] : offsets[i + 1]] for i in range(count)],
        }
    return out


# ---------------------------------------------------------------------- evaluation
def evaluate(
    certified: dict[str, Any],
    mode: str = "pose",
    method: str = "scfabrik",
    margin: float = 0.005,
    pipes: Any = None,
    arm: SnakeArm | None = None,
    **options: Any,
) -> list[dict[str, Any]]:
    """Run :func:`drake_snake.track` over the certified gauntlet; a list of per-pipe
    dicts (see :func:`summarise`). ``pipes``: indices to run (default all); ``arm``:
    None for the arm the set was certified for."""
    from drake_snake.tracking import track

    if arm is None:
        arm = certified.get("arm")
        arm = SnakeArm.paper() if arm is None else arm
    rows = []
    idx = range(len(certified["pipes"])) if pipes is None else pipes
    for i in idx:
        gp = certified["pipes"][i]
        feas = certified[mode]["feasible"][i]
        if not certified["done"][i] or not np.any(feas):
            continue
        pipe = gp.pipe()
        X = gp.targets(pipe)[feas]
        res = track(arm, X, mode=mode, pipe=pipe, method=method, clearance_margin=margin,
                    **options)  # fmt: skip
        rows.append(_row(arm, pipe, gp, res, margin, certified[mode]["q_minvar"][i][feas]))
    return rows


def _row(arm, pipe, gp, res, margin, q_minvar):
    """One pipe's figures; the clearances by :func:`dense_clearance` (not the solver's)."""
    Q = np.array([r.q for r in res.results])
    dense = getattr(res, "path", None)
    path_q = Q if dense is None or len(dense) == 0 else np.asarray(dense)
    steps = np.abs(np.diff(path_q, axis=0)) if len(path_q) > 1 else np.zeros((1, arm.nq))
    clear = np.array([dense_clearance(arm, pipe, q) for q in Q])
    if path_q is Q:
        path_clear = clear
    else:
        path_clear = np.array([dense_clearance(arm, pipe, q) for q in path_q])
    ok = np.array([r.success for r in res.results]) & (clear >= margin - 1e-6)
    var = np.var(np.degrees(Q), axis=1)
    var_min = np.var(np.degrees(q_minvar), axis=1)
    ratio = np.where(ok & (var_min > 0), var / np.where(var_min > 0, var_min, 1.0), np.nan)
    times = np.asarray(getattr(res, "step_times", ()), float)
    return {
        "pipe": gp.name,
        "family": gp.family,
        "n": len(Q),
        "ok": int(ok.sum()),
        "statuses": [r.status.value for r in res.results],
        "cold_clear": bool(ok[0]),
        "t_cold": float(times[0]) if len(times) else float("nan"),
        "max_step": float(steps.max()),
        "worst_status": _worst(res.results),
        "max_waypoint_step": float(np.max(np.abs(np.diff(Q, axis=0)))) if len(Q) > 1 else 0.0,
        "min_clearance": float(min(clear.min(), path_clear.min())),
        "contacts": int(np.sum(clear < 0.0) + (0 if path_q is Q else np.sum(path_clear < 0))),
        "times": times[1:],
        "substeps": int(res.substeps),
        "var_ratio": ratio,
    }


def _worst(results):
    bad = [r.status.value for r in results if not r.success]
    return max(set(bad), key=bad.count) if bad else "converged"


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The gauntlet table row of one method and mode."""
    n = sum(r["n"] for r in rows)
    times = np.concatenate([r["times"] for r in rows if len(r["times"])] or [np.zeros(0)])
    ratios = np.concatenate([r["var_ratio"] for r in rows] or [np.zeros(0)])
    ratios = ratios[np.isfinite(ratios)]
    statuses: dict[str, int] = {}
    for r in rows:
        for st in r["statuses"]:
            statuses[st] = statuses.get(st, 0) + 1
    return {
        "pipes": len(rows),
        "waypoints": n,
        "ok_frac": sum(r["ok"] for r in rows) / max(1, n),
        "pipes_all_ok": sum(r["ok"] == r["n"] for r in rows),
        "cold_frac": float(np.mean([r["cold_clear"] for r in rows])) if rows else float("nan"),
        "max_step_deg": math.degrees(max((r["max_step"] for r in rows), default=0.0)),
        "steps_over_3deg": sum(r["max_step"] > math.radians(3.0) for r in rows),
        "min_clear_mm": 1e3 * min((r["min_clearance"] for r in rows), default=float("inf")),
        "contacts": sum(r["contacts"] for r in rows),
        "t_med_ms": 1e3 * float(np.median(times)) if len(times) else float("nan"),
        "t_p95_ms": 1e3 * float(np.percentile(times, 95)) if len(times) else float("nan"),
        "substeps": sum(r["substeps"] for r in rows),
        "var_ratio_med": float(np.median(ratios)) if len(ratios) else float("nan"),
        "statuses": statuses,
    }
