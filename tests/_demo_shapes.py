"""Helpers shared by the classical-family tests (DMP-rot, DMP-bio+, Fig. 2): demos and measures."""

from __future__ import annotations

import numpy as np
from dmpbench.variants import Demo, Trajectory


def time_normalized_rmse(traj: Trajectory, demo: Demo, duration: float) -> np.ndarray:
    """Per-DoF RMSE of ``y(t)`` against the demo at the same normalized time ``t/T`` (t <= T).

    Returned relative to the demo's range per DoF.
    """
    keep = traj.t <= duration * (1 + 1e-9)
    u = traj.t[keep] / duration
    ref = np.column_stack([np.interp(u, demo.phase, demo.y[:, k]) for k in range(demo.n_dof)])
    err = np.sqrt(np.mean((traj.y[keep] - ref) ** 2, axis=0))
    return err / np.ptp(demo.y, axis=0)


def twisted_demo() -> Demo:
    """A non-planar 3-D demo (rest to rest, 2 s), so that mirroring changes its handedness."""
    t = np.linspace(0.0, 2.0, 401)
    u = t / 2.0
    sig = u**3 * (10 - 15 * u + 6 * u**2)
    y = np.column_stack(
        [sig, 0.3 * np.sin(np.pi * sig) + 0.4 * sig, 0.2 * np.sin(2 * np.pi * sig) + 0.3 * sig]
    )
    return Demo(t, y, derivative="central")


def signed_volume(traj: Trajectory, duration: float) -> float:
    """``det[y(T/4) - y0, y(T/2) - y0, y(3T/4) - y0]``: its sign is the path's handedness."""
    idx = [int(np.argmin(np.abs(traj.t - f * duration))) for f in (0.25, 0.5, 0.75)]
    return float(np.linalg.det(np.vstack([traj.y[i] - traj.y[0] for i in idx])))


def close_endpoint_demo(demo: Demo, axis: int = 2, gap: float = 1e-4) -> Demo:
    """``demo`` with one DoF's start-to-goal displacement cut to ``gap`` (a linear ramp removed).

    The other DoFs keep their displacement, so the start-to-goal vector stays long:
    only the per-axis (classical) scaling is ill-posed.
    """
    s = demo.phase
    shift = (demo.y[-1, axis] - demo.y[0, axis]) - gap
    y, dy = demo.y.copy(), demo.dy.copy()
    y[:, axis] -= shift * s
    dy[:, axis] -= shift / demo.duration
    return Demo(demo.t, y, dy, demo.ddy)


def chord_excursion(y: np.ndarray, start: np.ndarray, goal: np.ndarray) -> float:
    """Largest distance of the path ``y`` from the straight line through ``start`` and ``goal``."""
    u = (goal - start) / np.linalg.norm(goal - start)
    w = y - start
    return float(np.linalg.norm(w - np.outer(w @ u, u), axis=1).max())


def distance_to_polyline(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from each point (P, n) to the polyline through ``path`` (M, n)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    L2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    ap = points[:, None, :] - a[None]
    u = np.clip((ap * ab[None]).sum(axis=2) / L2, 0.0, 1.0)
    closest = a[None] + u[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2).min(axis=1)
