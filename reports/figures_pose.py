"""Pose figures (paper Figs. 9-11): the 3-D oriented path with frames, and velocity norms.

Reads runner trajectory CSVs of pose variants: ``y_0..y_6`` is the pose
``[x, y, z, qw, qx, qy, qz]``, ``dy``/``ddy`` its time derivatives (see
:mod:`variants.pose`); ``ω = 2 vec(Q̇ * Q̄)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from scenarios.runner import read_trajectory
from variants import quaternion as qt
from variants.base import Trajectory
from variants.pose import PoseDemo, PoseTrajectory


def rotation_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(M, 3, 3)`` of unit quaternions ``(M, 4)`` (scalar first)."""
    w, x, y, z = (q[:, i] for i in range(4))
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def _frames(ax: Any, p: np.ndarray, q: np.ndarray, length: float, alpha: float = 1.0) -> None:
    R = rotation_matrices(np.atleast_2d(q))
    for k, c in enumerate(("r", "g", "b")):
        d = R[:, :, k] * length
        ax.quiver(*np.atleast_2d(p).T, *d.T, color=c, alpha=alpha, linewidth=1)


def figure_pose(
    trajectory: Trajectory | str | Path,
    demo: PoseDemo | None = None,
    extras: Mapping[str, Any] | None = None,
    via_points: np.ndarray | None = None,
    n_frames: int = 8,
    path: str | Path | None = None,
) -> plt.Figure:
    """Oriented 3-D path (frames along it, demo dotted, via-points) and ||ṗ||, ||ω|| over time.

    Parameters
    ----------
    trajectory : Trajectory or path
        A pose trajectory (or the runner's CSV of it).
    demo : PoseDemo, optional
        Drawn dotted; its speeds are time-scaled by ``T_d/T_f`` (Sec. 5.3).
    extras : mapping, optional
        ``scenario.extras`` (used for ``T_f`` defaults only when given).
    via_points : array (L, 7), optional
        Poses drawn with their frames.
    """
    tr = read_trajectory(trajectory) if isinstance(trajectory, str | Path) else trajectory
    pt = PoseTrajectory.from_trajectory(tr)
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*pt.position.T, color="tab:blue", label="executed")
    idx = np.linspace(0, len(pt.t) - 1, n_frames).astype(int)
    span = float(np.ptp(pt.position, axis=0).max()) or 1.0
    _frames(ax, pt.position[idx], pt.quaternion[idx], 0.08 * span)
    if demo is not None:
        ax.plot(*demo.position.T, ":", color="c", label="demo")
    if via_points is not None and len(via_points):
        vp = np.atleast_2d(via_points)
        ax.scatter(*vp[:, :3].T, marker="*", color="r", s=40, label="via-points")
        _frames(ax, vp[:, :3], vp[:, 3:], 0.05 * span, alpha=0.6)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    T = float(pt.t[-1])
    for row, (val, label) in enumerate(
        (
            (np.linalg.norm(pt.velocity, axis=1), "||ṗ|| [m/s]"),
            (np.linalg.norm(pt.omega, axis=1), "||ω|| [rad/s]"),
        )
    ):
        a = fig.add_subplot(2, 2, 2 + 2 * row)
        a.plot(pt.t, val, color="tab:blue", label="execution")
        if demo is not None:
            scale = demo.duration / T
            if row == 0:
                d = np.linalg.norm(demo.dy[:, :3], axis=1)
            else:
                d = np.linalg.norm(qt.angular_velocity(demo.quaternion, demo.dy[:, 3:]), axis=1)
            a.plot(demo.phase * T, d * scale, color="tab:green", label="demo (time-scaled)")
        a.set_ylabel(label)
        a.grid(alpha=0.3)
        if row == 1:
            a.set_xlabel("time [s]")
            a.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
