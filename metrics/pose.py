"""Orientation metrics of pose trajectories (``y`` = 7-vector ``[p, Q]``).

The built-in metrics (:mod:`dmpbench.metrics.builtin`) measure the position part of
pose cells in metres (``goal_error``, ``via_point_error``, shape, RMSE, ...);
the metrics here are their orientation counterparts:

* ``orientation_goal_error_deg``: ``angle(Q(t_end), Q_g)``, ``Q_g`` the final
  goal orientation (counterpart of ``goal_error.position``);
* ``orientation_via_point_error_deg``: for every via-point counted by
  ``via_point_error`` (reached while active), ``angle(Q(t_c), Q_v)`` at the
  time ``t_c`` of the position's closest approach to it, i.e. how far the
  orientation is from the via-point's when the position passes it;
* peak angular velocity and acceleration.

``angle(Q1, Q2) = ||log(Q1 * Q2^-1)||`` after hemisphere selection
(:func:`dmpbench.variants.core.quaternion.angle`, docs/method-pose.md §2), in ``[0, 180]``°.
Angular rates come from the quaternion derivatives losslessly:
``ω = 2 vec(Q̇ * Q̄)``, ``ω̇ = 2 vec(Q̈ * Q̄)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..scenarios.scenario import CellResult
from ..variants.core import quaternion as qt
from ..variants.interface import FloatArray
from ..variants.pose.data import POSE_DIM, PoseTrajectory
from .alignment import dedupe
from .builtin.reaching import cell_via_point_errors
from .registry import NotApplicable, metric


def _pose(cell: CellResult) -> PoseTrajectory:
    tr = cell.trajectory
    if tr is None or tr.y.shape[1] != POSE_DIM or "orientation" not in cell.scenario.capabilities:
        raise NotApplicable("not a pose (position + quaternion) scenario")
    return PoseTrajectory.from_trajectory(tr)


def orientation_at(t: ArrayLike, q: ArrayLike, times: ArrayLike) -> FloatArray:
    """Orientations at ``times`` on the geodesic between the neighbouring samples.

    ``Q(t) = exp(λ log(Q_{k+1} * Q_k^-1)) * Q_k`` with ``λ = (t − t_k)/(t_{k+1} − t_k)``
    (slerp written with the maps of :mod:`dmpbench.variants.core.quaternion`); times outside
    ``[t_0, t_end]`` take the end samples.

    Parameters
    ----------
    t : array_like, shape (m,)
        Strictly increasing sample times (``m >= 2``).
    q : array_like, shape (m, 4)
        Unit quaternions.
    times : array_like, shape (k,)
        Query times.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or t.size < 2 or q.shape != (t.size, 4):
        raise ValueError(f"need times (m >= 2,) and quaternions (m, 4), got {t.shape}, {q.shape}")
    tv = np.asarray(times, dtype=float).reshape(-1)
    k = np.clip(np.searchsorted(t, tv, side="right") - 1, 0, t.size - 2)
    lam = np.clip((tv - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0)
    step = qt.logdiff(q[k + 1], q[k])
    return qt.product(qt.exp(lam[:, None] * step), q[k])


@metric(
    "orientation_goal_error_deg",
    "angle between the final orientation and the final goal orientation",
    "deg",
)
def orientation_goal_error_deg(cell: CellResult) -> float:
    """``2 atan2(||vec(Q Q̄_g)||, |w|)`` at the last sample, in degrees."""
    p = _pose(cell)
    g = cell.scenario.final_goal()[3:]
    return float(np.rad2deg(qt.angle(p.quaternion[-1], g)))


@metric(
    "orientation_via_point_error_deg",
    "M9 for orientation: angle between the orientation at the position's closest approach "
    "to each via-point counted by via_point_error and the via-point's orientation; "
    "max over them and count",
    "deg",
    sub_better={"n_counted": "neutral"},
)
def orientation_via_point_error_deg(cell: CellResult) -> dict[str, float]:
    """``angle(Q(t_c), Q_v)`` [deg] per counted via-point, ``max`` and ``n_counted``.

    ``t_c`` is the time of closest approach of the position path (the one
    ``via_point_error`` reports); ``Q(t_c)`` is interpolated geodesically
    (:func:`orientation_at`).  Sub-rows are named as in ``via_point_error``.
    """
    tr = _pose(cell)
    counted = [e for e in cell_via_point_errors(cell) if e.counted]
    if not counted:
        raise NotApplicable("no via-point was reached while active")
    t, q = dedupe(tr.t, tr.quaternion)
    q_at = orientation_at(t - t[0], q, [e.t_closest for e in counted])
    q_v = np.array([e.via.point[3:] for e in counted])
    deg = np.rad2deg(qt.angle(q_at, q_v))
    out: dict[str, float] = {"max": float(np.max(deg)), "n_counted": float(len(counted))}
    for e, d in zip(counted, deg, strict=True):
        key = f"{e.via.group}_{e.via.index}"
        if key in out:
            key = f"{key}@{e.via.t_on:g}s"
        out[key] = float(d)
    return out


@metric(
    "angular_velocity_peak",
    "max_t ||ω|| (spatial angular velocity)",
    "rad/s",
    better="neutral",
)
def angular_velocity_peak(cell: CellResult) -> float:
    """Peak angular speed."""
    return float(np.max(np.linalg.norm(_pose(cell).omega, axis=1)))


@metric(
    "angular_acceleration_peak",
    "max_t ||ω̇|| (spatial angular acceleration)",
    "rad/s²",
    better="neutral",
)
def angular_acceleration_peak(cell: CellResult) -> float:
    """Peak angular acceleration."""
    return float(np.max(np.linalg.norm(_pose(cell).domega, axis=1)))
