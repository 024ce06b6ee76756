"""Orientation metrics of pose trajectories (``y`` = 7-vector ``[p, Q]``; :mod:`variants.pose`).

Angular rates come from the quaternion derivatives losslessly:
``ω = 2 vec(Q̇ * Q̄)``, ``ω̇ = 2 vec(Q̈ * Q̄)``.  Position errors of pose runs
are the first three columns (``goal_error`` of the built-in metrics compares
whole 7-vectors).
"""

from __future__ import annotations

import numpy as np

from metrics.registry import NotApplicable, metric
from scenarios.scenario import CellResult
from variants import quaternion as qt
from variants.pose import POSE_DIM, PoseTrajectory


def _pose(cell: CellResult) -> PoseTrajectory:
    tr = cell.trajectory
    if tr is None or tr.y.shape[1] != POSE_DIM or "orientation" not in cell.scenario.capabilities:
        raise NotApplicable("not a pose (position + quaternion) scenario")
    return PoseTrajectory.from_trajectory(tr)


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


@metric("position_goal_error_pose", "||p(t_end) - p_g|| of a pose run (position part only)", "m")
def position_goal_error_pose(cell: CellResult) -> float:
    """Final position error of a pose run."""
    p = _pose(cell)
    return float(np.linalg.norm(p.position[-1] - cell.scenario.final_goal()[:3]))


@metric("angular_velocity_peak", "max_t ||ω|| (spatial angular velocity)", "rad/s")
def angular_velocity_peak(cell: CellResult) -> float:
    """Peak angular speed."""
    return float(np.max(np.linalg.norm(_pose(cell).omega, axis=1)))


@metric("angular_acceleration_peak", "max_t ||ω̇|| (spatial angular acceleration)", "rad/s²")
def angular_acceleration_peak(cell: CellResult) -> float:
    """Peak angular acceleration."""
    return float(np.max(np.linalg.norm(_pose(cell).domega, axis=1)))
