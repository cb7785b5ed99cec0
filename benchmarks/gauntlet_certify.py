"""Certify the pipe gauntlet independently of SCFABRIK: Drake InverseKinematics + SNOPT.

    .venv/bin/python benchmarks/gauntlet_certify.py [--count 100] [--jobs 1] [--redo]
        [--model alternating_snake_20.urdf] [--no-polish]

For every waypoint of every generated pipe (drake_snake.gauntlet.generate), in pose and
pointing mode, the arm's MultibodyPlant (the paper arm's by drake_snake.model.add_arm,
or with ``--model`` a corpus model's own URDF/SDF, whose pipes and paths are generated
for its SerialChain) is asked for a configuration that meets the target (position and
orientation / pointing constraints) and keeps every sampled point of the body polyline
(each segment, joint origin to the next or to the tool, on the body that carries it)
past the entry plane, and every segment's crossing of that plane, within
``bore - link radius - margin`` of the centerline polyline.
Feasibility decides: a constraints-only solve from the arm laid along the centerline
(and, for pointing, from the pose answer), then continuation from every certified
waypoint to its uncertified neighbours both ways along the path until nothing
changes, then the arm fed in and perturbed where waypoints are still missing. A
waypoint is certified when an answer meets the target to the tracking tolerances
(1e-5 m, 0.01 deg) and its clearance is at least the margin by both the pipe's exact
measure and dense sampling (drake_snake.gauntlet.dense_clearance); otherwise it is
dropped. Each certified answer is then polished with the Eq. 6 joint-angle variance
(§5.3) as the cost, from itself and from the previous waypoint's polished answer; the
polish is kept only when it checks and has lower variance (``--no-polish``: the
feasible q is kept as it is, and the file says so). The result (the q of least
variance) is written to drake_snake/data/gauntlet.npz (a corpus model's to
drake_snake/data/gauntlet_<model>.npz) after every pipe; a run cut short resumes from
it (``--redo`` recertifies everything).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import sys
import time

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import SnoptSolver, SolverOptions

from drake_snake.arm import SnakeArm
from drake_snake.gauntlet import (
    DEFAULT_COUNT,
    DEFAULT_SEED,
    certified_path,
    corpus_chain,
    corpus_plant,
    dense_clearance,
    generate,
    laid_along,
)
from drake_snake.model import add_arm, joint_names, link_names
from drake_snake.solvers import orientation_error
from drake_snake.tracking import interpolate_pose

MARGIN = 0.005
#: the bore constraint is posed this much tighter than the margin (sampling slack)
EXTRA = 0.0005
SAMPLES_PER_LINK = 9
TOL_POSITION = 1e-5
TOL_ORIENTATION = math.radians(0.01)
RESTARTS = 2
FEASIBILITY_ITERATIONS = 1000
POLISH_ITERATIONS = 300
PERTURBATION = 0.15  # rad, of the random restarts
#: the continuation's step (m, rad) when feeding the arm in towards a waypoint
FEED_STEP = 0.03
FEED_ANGLE = math.radians(6.0)


class Certifier:
    """Drake IK with bore constraints for one arm (the plant built once): the paper
    arm's plant (``model`` None) or a corpus model's own (its file in models/corpus/)."""

    def __init__(self, arm, model=None):
        self.arm = arm
        t = np.linspace(0.0, 1.0, SAMPLES_PER_LINK)
        if model is None:
            plant = MultibodyPlant(time_step=0.0)
            inst = add_arm(plant, SnakeArm(arm.n_modules, arm.link_lengths, arm.link_radii,
                                           arm.q_lower, arm.q_upper))  # fmt: skip
            plant.Finalize()
            self.links = [plant.GetBodyByName(n, inst).body_frame() for n in link_names(arm)]
            names = joint_names(arm)
            self.p_L = [np.vstack([a * t, 0 * t, 0 * t]) for a in arm.link_lengths]
            self.lengths = np.asarray(arm.link_lengths, float)
        else:
            plant, _, inst = corpus_plant(model)
            names = list(arm.joint_names)
            self.links, self.p_L = _segments(plant, inst, names, t)
            self.lengths = np.asarray(arm.segment_lengths, float)
        self.plant = plant
        self.ctx = plant.CreateDefaultContext()
        self.tool = plant.GetFrameByName("tool", inst)
        self.index = np.array([plant.GetJointByName(n, inst).position_start() for n in names])
        self.radii = np.repeat(arm.link_radii, SAMPLES_PER_LINK)
        self.solver = SnoptSolver()
        sid = self.solver.solver_id()
        # feasibility: constraints only, iterations enough to converge; the polish
        # (Eq. 6 cost) starts feasible
        self.options = SolverOptions()
        self.options.SetOption(sid, "Major step limit", 0.2)
        self.options.SetOption(sid, "Major iterations limit", FEASIBILITY_ITERATIONS)
        self.polish_options = SolverOptions()
        self.polish_options.SetOption(sid, "Major step limit", 0.2)
        self.polish_options.SetOption(sid, "Major iterations limit", POLISH_ITERATIONS)
        self.solves, self.infos = 0, {}
        n = arm.nq
        self.Q_var = 2.0 * (np.eye(n) - np.ones((n, n)) / n) / n

    def check_plant(self, rng, trials=5):
        """The largest tool-position and body-point differences (m) between the plant and
        the arm's FK at random q within the limits (the two must be one arm)."""
        worst = 0.0
        for _ in range(trials):
            q = rng.uniform(self.arm.q_lower, self.arm.q_upper)
            qp = self.to_plant(q)
            self.plant.SetPositions(self.ctx, qp)
            X = self.plant.CalcRelativeTransform(self.ctx, self.plant.world_frame(), self.tool)
            P, _ = self._points(qp)
            S = SAMPLES_PER_LINK
            J = self.arm.joint_points(q)
            worst = max(
                worst,
                float(np.max(np.abs(X.translation() - self.arm.fk(q)[:3, 3]))),
                float(np.max(np.abs(P[::S] - J[:-1]))),
                float(np.max(np.abs(P[S - 1 :: S] - J[1:]))),
            )
        return worst

    def to_arm(self, q_plant):
        return np.asarray(q_plant, float)[self.index]

    def to_plant(self, q):
        out = np.empty(len(self.index))
        out[self.index] = q
        return out

    def _points(self, q_plant):
        """Sampled link points (m, 3) and their Jacobian (m, 3, nq) w.r.t. q_plant."""
        self.plant.SetPositions(self.ctx, q_plant)
        world = self.plant.world_frame()
        P, J = [], []
        for F, p in zip(self.links, self.p_L, strict=True):
            P.append(self.plant.CalcPointsPositions(self.ctx, F, p, world).T)
            Jv = self.plant.CalcJacobianTranslationalVelocity(
                self.ctx, JacobianWrtVariable.kQDot, F, p, world, world
            )
            J.append(Jv.reshape(p.shape[1], 3, -1))
        return np.vstack(P), np.concatenate(J)

    def bore_constraint(self, pipe, free):
        """g(q) = min(h, dist - free) <= 0 per sampled point (h: entry-plane height)."""
        V = pipe.vertices
        a, ab = V[:-1], np.diff(V, axis=0)
        L2 = np.sum(ab * ab, axis=1)
        e, nrm = pipe.entry_point, pipe.entry_normal

        S = SAMPLES_PER_LINK
        first, last = np.arange(0, len(self.radii), S), np.arange(S - 1, len(self.radii), S)

        def values(q_plant):
            P, J = self._points(q_plant)
            u = np.clip(np.einsum("mkj,kj->mk", P[:, None, :] - a, ab) / L2, 0.0, 1.0)
            C = a + u[..., None] * ab
            d2 = np.sum((P[:, None, :] - C) ** 2, axis=2)
            k = np.argmin(d2, axis=1)
            c = C[np.arange(len(P)), k]
            diff = P - c
            dist = np.maximum(np.linalg.norm(diff, axis=1), 1e-12)
            g_bore = dist - free
            h = (P - e) @ nrm
            dbore = np.einsum("mi,mij->mj", diff / dist[:, None], J)
            dh = np.einsum("i,mij->mj", nrm, J)
            use_h = h < g_bore
            g = np.where(use_h, h, g_bore)
            dg = np.where(use_h[:, None], dh, dbore)
            # where a link crosses the entry plane, the crossing point within the bore
            # (the samples either side of the plane do not bound it)
            gc, dgc = -1.0, np.zeros(J.shape[2])
            for i0, i1 in zip(first, last, strict=True):
                hA, hB = h[i0], h[i1]
                if not (hA < 0.0 <= hB or hB < 0.0 <= hA):
                    continue
                t = hA / (hA - hB)
                A, B = P[i0], P[i1]
                x = A + t * (B - A) - e
                r = max(float(np.linalg.norm(x)), 1e-12)
                if r - free <= gc:
                    continue
                dt = (-dh[i0] * hB + hA * dh[i1]) / (hA - hB) ** 2
                dx = J[i0] + t * (J[i1] - J[i0]) + np.outer(B - A, dt)
                gc, dgc = r - free, (x / r) @ dx
            return np.append(g, gc), np.vstack([dg, dgc])

        def fn(x):
            if x.dtype == object:
                xv = ExtractValue(x).reshape(-1)
                g, dg = values(xv)
                return InitializeAutoDiff(g, dg @ ExtractGradient(x))
            return values(np.asarray(x, float))[0]

        return fn

    def _solve(self, pipe, X, mode, q_guess, margin, cost=False):
        """One SNOPT solve from q_guess: the target (position within 2e-6 m, the
        orientation or pointing within a fraction of the tolerance) and the bore as
        constraints; with ``cost`` also the Eq. 6 variance as its cost. q (SnakeArm
        order), clipped to the joint limits, or None."""
        ik = InverseKinematics(self.plant, self.plant.CreateDefaultContext(), True)
        world = self.plant.world_frame()
        p = X[:3, 3]
        ik.AddPositionConstraint(self.tool, np.zeros(3), world, p - 2e-6, p + 2e-6)
        # the orientation as positions of tool-fixed points seen from the target frame
        # (a trace bound on the rotation is ill-conditioned at a tight tolerance)
        d = float(np.mean(self.lengths))
        X_WA = RigidTransform(RotationMatrix(X[:3, :3]), p)
        w = 0.3 * TOL_ORIENTATION * d
        ik.AddPositionConstraint(self.tool, [d, 0.0, 0.0], world, X_WA,
                                 [-2.0 * d, -w, -w], [2.0 * d, w, w])  # fmt: skip
        if mode == "pose":
            ik.AddPositionConstraint(self.tool, [0.0, d, 0.0], world, X_WA,
                                     [-2.0 * d, -2.0 * d, -w], [2.0 * d, 2.0 * d, w])  # fmt: skip
        prog = ik.prog()
        qv = ik.q()
        free = pipe.radius - float(np.max(self.arm.link_radii)) - margin - EXTRA
        m = len(self.radii) + 1
        prog.AddConstraint(self.bore_constraint(pipe, free), np.full(m, -np.inf),
                           np.zeros(m), qv)  # fmt: skip
        if cost:
            prog.AddQuadraticCost(self.Q_var, np.zeros(len(qv)), qv, is_convex=True)
        prog.SetInitialGuess(qv, self.to_plant(q_guess))
        res = self.solver.Solve(prog, None, self.polish_options if cost else self.options)
        self.solves += 1
        self.infos[res.get_solver_details().info] = (
            self.infos.get(res.get_solver_details().info, 0) + 1
        )
        q = self.to_arm(res.GetSolution(qv))
        if not np.all(np.isfinite(q)):
            return None
        return np.clip(q, self.arm.q_lower, self.arm.q_upper)

    def feasible(self, pipe, X, mode, q_guess, margin):
        """The feasibility solve (constraints only) from q_guess: a q that passes
        :meth:`check`, or None. A start that passes already is returned as it is."""
        if self.check(pipe, X, mode, q_guess, margin):
            return np.array(q_guess, float)
        q = self._solve(pipe, X, mode, q_guess, margin)
        return q if q is not None and self.check(pipe, X, mode, q, margin) else None

    def polish(self, pipe, X, mode, q_start, margin):
        """The Eq. 6 least-variance answer from a start: a checked q, or None."""
        q = self._solve(pipe, X, mode, q_start, margin, cost=True)
        return q if q is not None and self.check(pipe, X, mode, q, margin) else None

    def check(self, pipe, X, mode, q, margin):
        """True when q meets X to the tracking tolerances and clears the bore."""
        T = self.arm.fk(q)
        if np.linalg.norm(T[:3, 3] - X[:3, 3]) > TOL_POSITION:
            return False
        if orientation_error(mode, T[:3, :3], X[:3, :3]) > TOL_ORIENTATION:
            return False
        exact = float(pipe.clearance(self.arm, q)[1])
        return exact >= margin and dense_clearance(self.arm, pipe, q) >= margin


def _segments(plant, inst, names, t):
    """The body frame carrying each segment of a chain read from ``plant`` (joint j's
    child body: the segment from joint j's origin to the next joint's, or to the tool,
    lies on it and the bodies welded to it) and the segment's points at fractions t in
    that frame, from the plant's own frames (constant: the frames are welded)."""
    ctx = plant.CreateDefaultContext()
    joints = [plant.GetJointByName(n, inst) for n in names]
    ends = [j.frame_on_parent() for j in joints[1:]] + [plant.GetFrameByName("tool", inst)]
    frames, points = [], []
    for joint, end in zip(joints, ends, strict=True):
        F = joint.child_body().body_frame()
        A = plant.CalcRelativeTransform(ctx, F, joint.frame_on_child()).translation()
        B = plant.CalcRelativeTransform(ctx, F, end).translation()
        frames.append(F)
        points.append(A[:, None] + np.outer(B - A, t))
    return frames, points


def feed_in(cert, pipe, X_goal, mode, margin, q_start):
    """Continuation: the tool moved in short steps from where the laid-along arm has it
    to X_goal, each solve warm-started from the last; the last q."""
    X0 = cert.arm.fk(q_start)
    dist = float(np.linalg.norm(X_goal[:3, 3] - X0[:3, 3]))
    ang = orientation_error("pose", X0[:3, :3], X_goal[:3, :3])
    k = int(min(40, max(2, math.ceil(max(dist / FEED_STEP, ang / FEED_ANGLE)))))
    q = q_start
    for j in range(1, k):
        qn = cert._solve(pipe, interpolate_pose(X0, X_goal, j / k), mode, q, margin)
        if qn is not None:
            q = qn
    return q


def _variance(q):
    return float(np.var(q))


def certify_mode(cert, pipe, X, mode, margin, laid, rng, seeds=None, polish=True):
    """Certify one path in one mode: (feasible (n,), q of least variance (n, nq)).

    Seeds (the pose answers, for pointing) and the laid-along arm at every waypoint,
    then continuation from every certified waypoint to its uncertified neighbours both
    ways along the path until nothing changes, then harder cold starts (the arm fed in,
    perturbations) where waypoints are still missing; each certified q is then polished
    towards the Eq. 6 least variance (kept only when it checks and is lower)."""
    arm = cert.arm
    n = len(X)
    Q = np.full((n, arm.nq), np.nan)
    ok = np.zeros(n, bool)
    tried = set()

    def attempt(i, q0, key):
        if ok[i] or (i, key) in tried:
            return False
        tried.add((i, key))
        q = cert.feasible(pipe, X[i], mode, q0, margin)
        if q is None:
            return False
        Q[i], ok[i] = q, True
        return True

    def continuation():
        changed = True
        while changed:
            changed = False
            for i in range(1, n):  # forward
                if ok[i - 1] and not ok[i]:
                    changed |= attempt(i, Q[i - 1], i - 1)
            for i in range(n - 2, -1, -1):  # backward
                if ok[i + 1] and not ok[i]:
                    changed |= attempt(i, Q[i + 1], i + 1)

    if seeds is not None:
        for i in range(n):
            if np.all(np.isfinite(seeds[i])):
                attempt(i, seeds[i], "seed")
    for i in range(n):
        attempt(i, laid, "laid")
    continuation()
    for i in range(n):
        if ok[i]:
            continue
        fed = feed_in(cert, pipe, X[i], mode, margin, laid)
        starts = [fed] + [arm.clip(fed + rng.normal(0.0, PERTURBATION, arm.nq))
                          for _ in range(RESTARTS)]  # fmt: skip
        for k, q0 in enumerate(starts):
            if attempt(i, q0, f"cold{k}"):
                continuation()
                break
    # the polish: from each waypoint's feasible q and from the laid-along arm's (where
    # that was not the feasible q: pointing seeded by the pose's polished answers),
    # then from the neighbours' polished answers forward and backward
    Qv = Q.copy()
    if not polish:
        return ok, Qv

    def improve(i, q0):
        qp = cert.polish(pipe, X[i], mode, q0, margin)
        if qp is not None and _variance(qp) < _variance(Qv[i]):
            Qv[i] = qp

    for i in np.nonzero(ok)[0]:
        improve(i, Q[i])
        if (i, "laid") not in tried:  # never tried (pointing seeded by the pose)
            q_laid = cert.feasible(pipe, X[i], mode, laid, margin)
            if q_laid is not None:
                improve(i, q_laid)
        if i >= 1 and ok[i - 1]:
            improve(i, Qv[i - 1])
    for i in range(n - 2, -1, -1):
        if ok[i] and ok[i + 1]:
            improve(i, Qv[i + 1])
    return ok, Qv


def certify_pipe(args):
    """(index, {mode: (feasible, q_minvar)}, seconds, SNOPT solves) of one pipe."""
    index, count, seed, margin, model, polish = args
    t0 = time.perf_counter()
    arm = _arm(model)
    gp = _pipes(count, seed, model)[index]
    cert = _certifier(arm, model)
    cert.solves, cert.infos = 0, {}
    pipe = gp.pipe()
    X = gp.targets(pipe)
    rng = np.random.default_rng([seed, index])
    laid = laid_along(arm, pipe)
    out = {}
    out["pose"] = certify_mode(cert, pipe, X, "pose", margin, laid, rng, polish=polish)
    # a pose answer meets the pointing target too: it seeds pointing
    out["pointing"] = certify_mode(cert, pipe, X, "pointing", margin, laid, rng,
                                   seeds=out["pose"][1], polish=polish)  # fmt: skip
    return index, out, time.perf_counter() - t0, cert.solves, dict(cert.infos)


_CERT = {}


def _arm(model):
    """The paper arm (None) or the corpus model's SerialChain, read once per process."""
    key = ("arm", model)
    if key not in _CERT:
        _CERT[key] = SnakeArm.paper() if model is None else corpus_chain(model)
    return _CERT[key]


def _pipes(count, seed, model):
    """The generated pipes for the model's arm, once per process."""
    key = ("pipes", count, seed, model)
    if key not in _CERT:
        _CERT[key] = generate(count, seed, arm=None if model is None else _arm(model))
    return _CERT[key]


def _certifier(arm, model=None):
    key = ("cert", model)
    if key not in _CERT:
        _CERT[key] = Certifier(arm, model)
        if model is not None:
            # the independent plant and the chain must be one arm
            err = _CERT[key].check_plant(np.random.default_rng(0))
            if err > 1e-9:
                raise RuntimeError(f"the plant of {model} and its chain differ by {err:.3g} m")
    return _CERT[key]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=DEFAULT_COUNT)
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--margin", type=float, default=MARGIN)
    ap.add_argument("--model", default=None,
                    help="a corpus model file (models/corpus/), default the paper arm")  # fmt: skip
    ap.add_argument("--out", default=None, help="default: certified_path(model)")
    ap.add_argument("--no-polish", action="store_true",
                    help="keep the feasible q (no Eq. 6 polish; faster)")  # fmt: skip
    ap.add_argument("--only", type=int, nargs="*", help="pipe indices (a dry run, not saved)")
    ap.add_argument("--redo", action="store_true", help="recertify pipes already done")
    a = ap.parse_args(argv)
    if a.out is None:
        a.out = str(certified_path(a.model))
    pipes = _pipes(a.count, a.seed, a.model)  # generated before the workers fork
    results = {} if a.redo or a.only else _resume(a, pipes)
    todo = a.only if a.only else [i for i in range(a.count) if i not in results]
    if results:
        print(f"resuming: {len(results)} pipes done, {len(todo)} to go", flush=True)
    t0 = time.time()
    work = [(i, a.count, a.seed, a.margin, a.model, not a.no_polish) for i in todo]
    data = None
    with multiprocessing.get_context("fork").Pool(a.jobs) as pool:
        for i, out, sec, solves, infos in pool.imap_unordered(certify_pipe, work):
            results[i] = out
            f = out["pose"][0]
            g = out["pointing"][0]
            print(f"{pipes[i].name}: pose {f.sum()}/{len(f)}, pointing {g.sum()}/{len(g)}"
                  f"  {sec:.1f} s, {solves} solves, SNOPT info {infos}"
                  f"  ({time.time() - t0:.0f} s)", flush=True)  # fmt: skip
            if not a.only:
                data = _save(a, pipes, results)  # after every pipe: a run can be cut short
    if data is None:
        if a.only:
            return 0
        data = _save(a, pipes, results)
    for mode in ("pose", "pointing"):
        f = data[f"{mode}_feasible"]
        print(f"{mode}: {f.sum()}/{len(f)} waypoints certified")
    print(f"wrote {a.out} in {time.time() - t0:.0f} s")
    return 0


def _resume(a, pipes):
    """The pipes already certified in ``a.out`` with the same seed and margin (and the
    same centerlines), as results; {} when there is nothing to resume."""
    try:
        with np.load(a.out, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError):
        return {}
    if int(data["seed"]) != a.seed or float(data["margin"]) != a.margin:
        return {}
    if (str(data["model"]) if "model" in data else None) != a.model:
        return {}
    done = data["done"].astype(bool)
    results = {}
    for i in range(min(int(data["count"]), a.count)):
        c = data["centerlines"][data["c_offsets"][i] : data["c_offsets"][i + 1]]
        if not done[i] or c.shape != pipes[i].centerline.shape:
            continue
        if not np.allclose(c, pipes[i].centerline, atol=1e-9):
            continue
        lo, hi = data["offsets"][i], data["offsets"][i + 1]
        results[i] = {
            mode: (data[f"{mode}_feasible"][lo:hi].astype(bool), data[f"{mode}_q_minvar"][lo:hi])
            for mode in ("pose", "pointing")
        }
    return results


def _save(a, pipes, results):
    """Write the certified set; pipes not yet certified are marked in ``done``."""
    nq = _arm(a.model).nq
    offsets = np.concatenate([[0], np.cumsum([len(p.s) for p in pipes])])
    c_off = np.concatenate([[0], np.cumsum([len(p.centerline) for p in pipes])])
    data = {
        "seed": a.seed,
        "count": a.count,
        "margin": a.margin,
        "offsets": offsets,
        "c_offsets": c_off,
        "centerlines": np.vstack([p.centerline for p in pipes]),
        "done": np.array([i in results for i in range(a.count)]),
    }
    if a.model is not None:
        # a corpus model's paths depend on its chain: the file names the model and
        # keeps the waypoints' arc lengths and rolls, which load_certified checks
        data["model"] = a.model
        data["s"] = np.concatenate([p.s for p in pipes])
        data["roll"] = np.concatenate([p.roll for p in pipes])
        data["polished"] = not a.no_polish
    for mode in ("pose", "pointing"):
        empty = [(np.zeros(len(p.s), bool), np.full((len(p.s), nq), np.nan)) for p in pipes]
        got = [results[i][mode] if i in results else empty[i] for i in range(a.count)]
        data[f"{mode}_feasible"] = np.concatenate([g[0] for g in got])
        data[f"{mode}_q_minvar"] = np.vstack([g[1] for g in got])
    tmp = f"{a.out}.tmp.npz"
    np.savez_compressed(tmp, **data)
    os.replace(tmp, a.out)
    return data


if __name__ == "__main__":
    sys.exit(main())
