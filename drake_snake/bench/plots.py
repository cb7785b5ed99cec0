"""The bench's plots (PNG): Figs. 11, 13, 16/18-like joint angles, the Table IV pipe
target, the module-count sweep. Drawn with matplotlib's object API on an Agg canvas:
no global backend switch, no pyplot state."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from drake_snake.bench.runner import DRAKE_IK, SCALING_METHODS
from drake_snake.bench.stats import eq6_variance, signed_max_angle

__all__ = ["COLORS", "draw_plots", "new_figure"]

#: the paper's colours: blue for the reference method, red for the proposed one
COLORS = {
    "scfabrik": "tab:red",
    "fabrik": "tab:blue",
    "two_layer": "tab:cyan",
    "dls": "tab:green",
    DRAKE_IK: "tab:pink",
    "drake_ik_snopt": "tab:purple",
    "drake_ik_ipopt": "tab:brown",
}


def new_figure(nrows=1, ncols=1, figsize=(7, 4)):
    """A Figure on its own Agg canvas and its axes (squeezed as pyplot.subplots does)."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes[0, 0] if nrows == ncols == 1 else axes


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def _joint_axes(ax, nq, title):
    ax.axhline(0.0, color="0.8", lw=0.8)
    ax.set_xlabel("joint index (odd: yaw, even: pitch)")
    ax.set_ylabel("joint angle [deg]")
    ax.set_xticks(range(1, nq + 1, max(1, nq // 10)))
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)


def _plot_q(ax, q, label, color, style="-o"):
    q = np.degrees(np.asarray(q))
    ax.plot(np.arange(1, q.size + 1), q, style, ms=3.5, lw=1.4, color=color, label=label)


def draw_plots(bench, out_dir):
    """The PNGs: Figs. 11, 13, 16/18-like joint-angle plots, the pipe target, scaling."""
    figures = [_fig11(bench, out_dir), _fig13(bench, out_dir), _fig16_18(bench, out_dir)]
    figures.append(_table_iv(bench, out_dir))
    worst = bench.plots.get("gauntlet", {}).get("worst")
    if worst is not None:
        g = bench.plots["gauntlet"]
        figures.append(draw_gauntlet_worst(worst, g["margin"], out_dir, g.get("certified")))
    figures.append(_scaling(bench, out_dir))
    return [path for path in figures if path is not None]


def _fig11(bench, out_dir):
    """Fig. 11-like: traditional vs improved, and the random set's first target."""
    # traditional vs improved, position + pointing, no limits, target 1
    t3 = bench.plots.get("table_iii", {})
    if not (("fabrik", "pointing", "free") in t3 and ("scfabrik", "pointing", "free") in t3):
        return None
    fig, axes = new_figure(1, 2, figsize=(11, 4))
    axes = axes[0]
    for m, label in (("fabrik", "traditional FABRIK"), ("scfabrik", "SCFABRIK")):
        q = t3[(m, "pointing", "free")][0]
        _plot_q(axes[0], q, f"{label} (max {signed_max_angle(q):.1f} deg)", COLORS[m])
    _joint_axes(axes[0], 20, "Fig. 11-like: position + pointing, no joint limits, target 1")
    axes[0].legend(fontsize=8)
    first = bench.plots.get("random_first", {})
    for m, (q, ok) in first.items():
        label = f"{m} ({'solved' if ok else 'not solved'})"
        _plot_q(axes[1], q, label, COLORS[m], "-o" if m == "scfabrik" else "-.")
    _joint_axes(axes[1], 20, "full pose, +-45 deg limits, random-set target 1")
    axes[1].legend(fontsize=8)
    return _save(fig, out_dir / "fig11_joint_angles.png")


def _fig13(bench, out_dir):
    """Fig. 13-like: without vs with joint-limit avoidance (§4.1)."""
    # in the shared passes; the target where the traditional method without limits
    # bends most
    t3 = bench.plots.get("table_iii", {})
    fa, fb = ("fabrik", "pointing", "free"), ("fabrik", "pointing", "+-45 deg")
    sb = ("scfabrik", "pointing", "+-45 deg")
    if not (fa in t3 and fb in t3):
        return None
    i = int(np.argmax([np.max(np.abs(q)) for q in t3[fa]]))
    fig, ax = new_figure(figsize=(7, 4))
    _plot_q(ax, t3[fa][i], "traditional FABRIK, no joint limits", "tab:blue")
    _plot_q(ax, t3[fb][i], "traditional FABRIK, +-45 deg (limit avoidance)", "tab:red")
    if sb in t3:
        _plot_q(ax, t3[sb][i], "SCFABRIK, +-45 deg", "0.4", "--s")
    ax.axhspan(-45, 45, color="tab:red", alpha=0.06)
    _joint_axes(ax, t3[fa][i].size, f"Fig. 13-like: position + pointing, target {i + 1}")
    ax.legend(fontsize=8)
    return _save(fig, out_dir / "fig13_joint_limits.png")


def _fig16_18(bench, out_dir):
    """Figs. 16 and 18-like: the roll in the pipe, before (T0, 5 DOF) and after (T1, 6 DOF)."""
    roll = bench.plots.get("roll_shapes")
    if not (roll and roll["q"]):
        return None
    ms = list(roll["q"])
    fig = Figure(figsize=(5.2 * len(ms), 4))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(ms), squeeze=False)
    rows = {r["method"]: r for r in bench.rows.get("roll_shapes", [])}
    for ax, m in zip(axes[0], ms, strict=True):
        r = rows[m]
        _plot_q(ax, roll["q0"], "T0: position + pointing (SCFABRIK)", "tab:blue")
        _plot_q(
            ax, roll["q"][m], f"T1: + roll {roll['roll_deg']:.0f} deg, {r['status']}", "tab:red"
        )
        fig_no = {"two_layer": "Fig. 16-like: ", "scfabrik": "Fig. 18-like: "}.get(m, "")
        title = (
            f"{fig_no}{m}, {roll['scenario']}\nlargest joint change "
            f"{r['max_joint_change_deg']:.1f} deg, clearance {r['clearance_mm']:.1f} mm"
        )
        _joint_axes(ax, roll["q0"].size, title)
        ax.legend(fontsize=8)
    return _save(fig, out_dir / "fig16_18_roll_in_pipe.png")


def _table_iv(bench, out_dir):
    """The Table IV target: every method's joint angles."""
    t4 = bench.plots.get("table_iv")
    if not (t4 and t4["q"]):
        return None
    fig, ax = new_figure(figsize=(7, 4))
    for m, q in t4["q"].items():
        _plot_q(
            ax,
            q,
            f"{m} (var {eq6_variance(q):.1f} deg2)",
            COLORS[m],
            "-o" if m == "scfabrik" else "-.",
        )
    _joint_axes(
        ax,
        next(iter(t4["q"].values())).size,
        f"Table IV target: {t4['scenario']}, last waypoint, cold start",
    )
    ax.legend(fontsize=8)
    return _save(fig, out_dir / "table_iv_pipe_target.png")


def _scaling(bench, out_dir):
    """The scaling curve: median pose-solve time per module count."""
    rows = bench.rows.get("scaling", [])
    if not (rows):
        return None
    fig, ax = new_figure(figsize=(6.5, 4))
    for m in SCALING_METHODS:
        rs = [r for r in rows if r["method"] == m]
        if not rs:
            continue
        n = [r["modules"] for r in rs]
        t = [r["time_median_ms"] for r in rs]
        ax.loglog(n, t, "-o", color=COLORS[m], label=m)
        for x, y, r in zip(n, t, rs, strict=True):
            ax.annotate(
                f"{100 * r['success']:.0f}%",
                (x, y),
                textcoords="offset points",
                xytext=(4, 4),
                fontsize=7,
                color=COLORS[m],
            )
    every = [r["time_median_ms"] for r in rows if r["time_median_ms"]]
    ticks = [
        t
        for t in (0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500)
        if min(every) / 1.5 <= t <= max(every) * 1.5
    ]
    ax.set_yticks(ticks)
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.set_xticks(list(bench.sizes.module_counts))
    ax.set_xlabel("modules (2 joints each)")
    ax.set_ylabel("median time per pose solve [ms]")
    ax.set_title("Scaling, pose mode (labels: success rate)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _save(fig, out_dir / "scaling.png")


def draw_gauntlet_worst(worst, margin, out_dir, certified=None):
    """The gauntlet's worst SCFABRIK pipe: every joint angle over the dense path (the
    waypoints marked), its dense clearance, and the arm in the pipe (projected on the
    centerline's principal plane) at its waypoints. ``certified``: the set it came from
    (None: the paper arm's)."""
    from drake_snake.arm import SnakeArm
    from drake_snake.gauntlet import dense_clearance, generate

    res, row = worst["res"], worst["row"]
    if certified is None:
        arm = SnakeArm.paper()
        gp = generate(worst["index"] + 1)[worst["index"]]
    else:
        arm, gp = certified["arm"], certified["pipes"][worst["index"]]
    pipe = gp.pipe()
    path = np.asarray(res.path) if res.path is not None and len(res.path) else res.q
    fig = Figure(figsize=(15, 4.2))
    FigureCanvasAgg(fig)
    ax_q, ax_c, ax_p = fig.subplots(1, 3, squeeze=True)
    k = np.arange(len(path))
    for j in range(path.shape[1]):
        ax_q.plot(k, np.degrees(path[:, j]), lw=1.0)
    for i in res.path_index:
        ax_q.axvline(i, color="0.85", lw=0.6, zorder=0)
    ax_q.set_xlabel("configuration along the dense path (grey: waypoints)")
    ax_q.set_ylabel("joint angle [deg]")
    ax_q.set_title(
        f"gauntlet worst case: {row['pipe']}, {worst['mode']}, tracked+clear "
        f"{row['ok']}/{row['n']}, max step {np.degrees(row['max_step']):.1f} deg",
        fontsize=9,
    )
    ax_q.grid(alpha=0.3)
    clear = [1e3 * dense_clearance(arm, pipe, q) for q in path]
    ax_c.plot(k, clear, color="tab:red", lw=1.2)
    ax_c.axhline(1e3 * margin, color="0.4", ls="--", lw=0.8, label="margin")
    ax_c.axhline(0.0, color="k", lw=0.8)
    ax_c.set_xlabel("configuration along the dense path")
    ax_c.set_ylabel("clearance (dense sampling) [mm]")
    title = f"min {row['min_clearance'] * 1e3:.1f} mm, in wall {row['contacts']}"
    ax_c.set_title(title, fontsize=9)
    ax_c.legend(fontsize=8)
    ax_c.grid(alpha=0.3)
    # the picture: the centerline's principal plane through its mean
    C = pipe.vertices
    mean = C.mean(axis=0)
    _, _, Vt = np.linalg.svd(C - mean)
    E = Vt[:2].T
    ss = np.linspace(0.0, pipe.length, 300)
    cl = np.array([pipe.point_at(si)[0] for si in ss])
    xy = (cl - mean) @ E
    ax_p.plot(xy[:, 0], xy[:, 1], color="0.5", lw=1.0, ls="--", label="centerline")
    t2 = np.gradient(xy, axis=0)
    nrm = np.column_stack([-t2[:, 1], t2[:, 0]]) / np.linalg.norm(t2, axis=1)[:, None]
    for side in (-1.0, 1.0):
        w = xy + side * pipe.radius * nrm
        ax_p.plot(w[:, 0], w[:, 1], color="0.3", lw=0.8, label="bore" if side > 0 else None)
    for n, i in enumerate(res.results):
        P = (arm.joint_points(i.q) - mean) @ E
        ok = i.success
        ax_p.plot(P[:, 0], P[:, 1], "-", lw=0.9, color="tab:blue" if ok else "tab:red",
                  alpha=0.35 + 0.65 * (n == len(res.results) - 1))  # fmt: skip
    ax_p.set_aspect("equal")
    ax_p.set_title("the arm at each waypoint (red: not converged), projected", fontsize=9)
    ax_p.legend(fontsize=8)
    return _save(fig, out_dir / "gauntlet_worst_case.png")
