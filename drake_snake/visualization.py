"""Meshcat and matplotlib helpers: pipe, target path and triad, recording to HTML, plots.

Everything here draws; nothing decides. The station calls these when it is handed a
Meshcat, the demo calls the recording and plotting ones.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatParams, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_snake.arm import check_finite_array

__all__ = [
    "PATH_PATH",
    "PIPE_PATH",
    "TARGET_PATH",
    "TargetTriadPublisher",
    "draw_path",
    "draw_pipe",
    "draw_triad",
    "make_meshcat",
    "plot_joint_angles",
    "set_camera",
    "start_recording",
    "stop_recording",
    "write_html",
]

#: Meshcat paths of what these helpers draw (the arm is MeshcatVisualizer's, under
#: ``/drake/illustration`` (and ``/drake/proximity``)).
PIPE_PATH = "/drake_snake/pipe"
PATH_PATH = "/drake_snake/target_path"
TARGET_PATH = "/drake_snake/target"
#: Default frame rate of the recorded animation and of the target triad's publisher (Hz);
#: a run records at its scenario's ``visualization.publish_period``.
RECORDING_FPS = 32.0


def make_meshcat() -> Meshcat:
    """A Meshcat server bound to localhost on a free port."""
    return Meshcat(MeshcatParams(host="localhost", port=0))


def draw_pipe(
    meshcat: Meshcat,
    pipe: Any,
    X_WB: Any = None,
    path: str = PIPE_PATH,
    rgba: Rgba | None = None,
    sides: int = 32,
) -> None:
    """The pipe's bore as a semi-transparent, double-sided tube mesh (world frame)."""
    from drake_snake.scene import tube_mesh

    X_WB = np.eye(4) if X_WB is None else np.asarray(X_WB, dtype=float)
    V = np.asarray(pipe.vertices, dtype=float) @ X_WB[:3, :3].T + X_WB[:3, 3]
    points, faces = tube_mesh(V, float(pipe.radius), sides)
    rgba = Rgba(0.55, 0.7, 0.85, 0.25) if rgba is None else rgba
    meshcat.SetTriangleMesh(
        path, np.asfortranarray(points.T), np.asfortranarray(faces.T), rgba, wireframe=False
    )


def set_camera(
    meshcat: Meshcat,
    points: Any,
    direction: Sequence[float] = (-0.6, -1.0, 0.8),
    distance_scale: float = 0.9,
) -> None:
    """Aim Meshcat's camera at the middle of ``points`` (N, 3) from ``direction``, far
    enough back to see all of them."""
    P = check_finite_array("points", points, (None, 3))
    lo, hi = P.min(axis=0), P.max(axis=0)
    centre = 0.5 * (lo + hi)
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    reach = max(0.5, float(np.linalg.norm(hi - lo)))
    meshcat.SetCameraPose(centre + distance_scale * reach * d, centre)


def draw_path(
    meshcat: Meshcat,
    points: Any,
    path: str = PATH_PATH,
    rgba: Rgba | None = None,
    line_width: float = 2.0,
) -> None:
    """A polyline through ``points`` (N, 3), e.g. the target positions."""
    P = check_finite_array("points", points, (None, 3))
    if P.shape[0] < 2:
        raise ValueError("a path needs at least 2 points")
    rgba = Rgba(0.1, 0.6, 0.1, 1.0) if rgba is None else rgba
    meshcat.SetLine(path, np.asfortranarray(P.T), line_width, rgba)


def draw_triad(
    meshcat: Meshcat,
    path: str = TARGET_PATH,
    length: float = 0.08,
    radius: float = 0.004,
    opacity: float = 1.0,
) -> None:
    """A frame triad (x red, y green, z blue cylinders) at ``path``; move it with SetTransform."""
    h = 0.5 * length
    # a Cylinder's axis is its z: turn it onto x (about y) and onto y (about x)
    axes = (
        ("x", RotationMatrix.MakeYRotation(math.pi / 2), [h, 0, 0], Rgba(1, 0, 0, opacity)),
        ("y", RotationMatrix.MakeXRotation(-math.pi / 2), [0, h, 0], Rgba(0, 1, 0, opacity)),
        ("z", RotationMatrix(), [0, 0, h], Rgba(0, 0, 1, opacity)),
    )
    for name, R, p, color in axes:
        meshcat.SetObject(f"{path}/{name}", Cylinder(radius, length), color)
        meshcat.SetTransform(f"{path}/{name}", RigidTransform(R, p))


class TargetTriadPublisher(LeafSystem):
    """Moves a Meshcat triad to the pose on its ``X_WT`` input (abstract RigidTransform).

    Publishes periodically and at initialization; the time is passed to Meshcat so the
    triad is part of a recording.
    """

    def __init__(
        self, meshcat: Meshcat, path: str = TARGET_PATH, period: float = 1.0 / RECORDING_FPS
    ) -> None:
        super().__init__()
        from pydrake.common.value import AbstractValue

        self._meshcat = meshcat
        self._path = path
        self._port = self.DeclareAbstractInputPort("X_WT", AbstractValue.Make(RigidTransform()))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)
        draw_triad(meshcat, path)

    def _publish(self, context: Any) -> None:
        X = self._port.Eval(context)
        if np.all(np.isfinite(X.GetAsMatrix4())):
            self._meshcat.SetTransform(self._path, X, context.get_time())


def start_recording(meshcat: Meshcat, fps: float = RECORDING_FPS, live: bool = True) -> None:
    """Record every later SetTransform/SetProperty that carries a time (MeshcatVisualizer's do);
    with ``live`` they are also sent to the open Meshcat as they come, else only recorded."""
    meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=live)


def stop_recording(meshcat: Meshcat) -> None:
    """Stop recording and publish the animation to the Meshcat scene (play it back there)."""
    meshcat.StopRecording()
    meshcat.PublishRecording()


def write_html(meshcat: Meshcat, path: str | Path) -> Path:
    """Write Meshcat's scene, with its published animation, as one standalone HTML file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return path


def plot_joint_angles(
    times: Any, q: Any, path: str | Path, limits: Any = None, title: str = "Joint angles"
) -> Path:
    """Plot q(t) (yaw joints solid, pitch joints dashed) to a PNG; returns the path.

    ``times`` (N,), ``q`` (N, nq) in radians (plotted in degrees); ``limits`` an
    optional (lower, upper) pair of scalars or (nq,) arrays drawn as grey lines.
    """
    # matplotlib's object API: a Figure of its own, no pyplot, no global backend switch
    # (a notebook's inline backend stays as it is)
    import matplotlib
    from matplotlib.figure import Figure

    t = check_finite_array("times", times, (None,))
    Q = check_finite_array("q", q, (t.shape[0], None))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(10, 5), dpi=100)
    ax = fig.subplots()
    cmap = matplotlib.colormaps["viridis"]
    n_modules = max(1, Q.shape[1] // 2)
    for j in range(Q.shape[1]):
        k = j // 2
        ax.plot(
            t,
            np.degrees(Q[:, j]),
            color=cmap(k / max(1, n_modules - 1)),
            linestyle="-" if j % 2 == 0 else "--",
            linewidth=1.2,
            label=f"{'yaw' if j % 2 == 0 else 'pitch'} {k}",
        )
    if limits is not None:
        for lim in limits:
            for value in np.unique(np.atleast_1d(lim)):
                ax.axhline(np.degrees(value), color="0.6", linewidth=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=4, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path)
    return path
