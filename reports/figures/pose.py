"""Pose figures (paper Figs. 9-11): the 3-D oriented path with frames, and velocity norms.

Drawn on :class:`matplotlib.figure.Figure` objects (no pyplot).  Reads the
trajectory CSVs of pose variants: ``y_0..y_6`` is the pose
``[x, y, z, qw, qx, qy, qz]``, ``dy_0..dy_5`` the velocity ``[ṗ, ω]`` and ``ddy``
the acceleration ``[p̈, ω̇]`` (see :mod:`dmpbench.variants.pose.data`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from ...engine.store import read_trajectory
from ...variants.core import quaternion as qt
from ...variants.interface import Trajectory
from ...variants.pose.data import PoseDemo, PoseTrajectory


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


#: Colours of the via-point groups, in order of appearance.
GROUP_COLOURS = ("tab:red", "tab:purple", "tab:orange", "tab:brown")


def obstacle_faces(obstacle: Mapping[str, Any]) -> list[np.ndarray]:
    """The six faces ``(4, 3)`` of the obstacle block of ``scenario.extras["obstacle"]``.

    The block is axis-aligned, centred at ``center = (x, y)`` with
    ``size = (sx, sy, sz)``, and stands on the work surface ``z = 0`` (the
    plane the boxes and the carton targets rest on, :mod:`dmpbench.scenarios.pose`).
    """
    try:
        cx, cy = (float(v) for v in obstacle["center"])
        sx, sy, sz = (float(v) for v in obstacle["size"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(
            f"obstacle needs 'center' (x, y) and 'size' (sx, sy, sz), got {obstacle!r}"
        ) from exc
    x = (cx - sx / 2, cx + sx / 2)
    y = (cy - sy / 2, cy + sy / 2)
    z = (0.0, sz)
    c = np.array([[x[i], y[j], z[k]] for k in (0, 1) for j in (0, 1) for i in (0, 1)])
    quads = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
    return [c[list(q)] for q in quads]


def _via_point_groups(
    via_points: np.ndarray | Mapping[str, np.ndarray] | None,
) -> dict[str, np.ndarray]:
    if via_points is None:
        return {}
    items: Iterable[tuple[str, np.ndarray]]
    if isinstance(via_points, Mapping):
        items = via_points.items()
    else:
        items = (("", via_points),)
    groups = {}
    for g, p in items:
        arr = np.atleast_2d(np.asarray(p, dtype=float))
        if arr.size == 0:
            continue
        if arr.shape[1] != 7:
            raise ValueError(
                f"via-points{f' of group {g!r}' if g else ''} must be poses (L, 7), "
                f"got shape {arr.shape}"
            )
        groups[str(g)] = arr
    return groups


def figure_pose(
    trajectory: Trajectory | str | Path,
    demo: PoseDemo | None = None,
    extras: Mapping[str, Any] | None = None,
    via_points: np.ndarray | Mapping[str, np.ndarray] | None = None,
    n_frames: int = 8,
    path: str | Path | None = None,
) -> Figure:
    """Oriented 3-D path (frames along it, demo dotted, via-points, obstacle) and ||ṗ||, ||ω||.

    Parameters
    ----------
    trajectory : Trajectory or path
        A pose trajectory (or the runner's CSV of it).
    demo : PoseDemo, optional
        Drawn dotted; its speeds are time-scaled by ``T_d/T_f`` (Sec. 5.3).
    extras : mapping, optional
        ``scenario.extras``; its ``"obstacle"`` (``center``, ``size``) is drawn
        as a grey block (:func:`obstacle_faces`).
    via_points : array (L, 7) or mapping of group name to array (L, 7), optional
        Poses drawn with their frames; one colour and legend entry per group
        (``"via-points (<group>)"``).
    n_frames : int
        Frames drawn along the executed path.
    path : path, optional
        Where to save the PNG.

    Returns
    -------
    matplotlib.figure.Figure
        The 3-D axes are ``fig.axes[0]``: one scatter collection per via-point
        group (labelled) and one ``Poly3DCollection`` labelled ``"obstacle"``.
    """
    tr = read_trajectory(trajectory) if isinstance(trajectory, str | Path) else trajectory
    pt = PoseTrajectory.from_trajectory(tr)
    groups = _via_point_groups(via_points)
    fig = Figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*pt.position.T, color="tab:blue", label="executed")
    idx = np.linspace(0, len(pt.t) - 1, n_frames).astype(int)
    span = float(np.ptp(pt.position, axis=0).max()) or 1.0
    _frames(ax, pt.position[idx], pt.quaternion[idx], 0.08 * span)
    if demo is not None:
        ax.plot(*demo.position.T, ":", color="c", label="demo")
    for k, (g, vp) in enumerate(groups.items()):
        colour = GROUP_COLOURS[k % len(GROUP_COLOURS)]
        label = f"via-points ({g})" if g else "via-points"
        ax.scatter(*vp[:, :3].T, marker="*", color=colour, s=40, label=label)
        _frames(ax, vp[:, :3], vp[:, 3:], 0.05 * span, alpha=0.6)
    obstacle = (extras or {}).get("obstacle")
    if obstacle is not None:
        block = Poly3DCollection(
            obstacle_faces(obstacle), facecolor="0.6", edgecolor="0.3", alpha=0.35
        )
        block.set_label("obstacle")
        ax.add_collection3d(block)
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
