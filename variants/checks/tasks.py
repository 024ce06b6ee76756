"""The synthetic demos and execution requests the conformance checks run variants on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core import quaternion as qt
from ..core.inputs import FloatArray
from ..data import Demo

#: DoFs of a pose ``[x, y, z, q_w, q_x, q_y, q_z]``: variants claiming ``orientation`` are
#: checked on :func:`synthetic_pose_demo` instead of the 1-D and 2-D demos.
POSE_DOF = 7


def synthetic_demo(n_dof: int, n_samples: int = 201, duration: float = 1.0) -> Demo:
    """A smooth point-to-point demo with a sideways bump and exact derivatives.

    ``y(t) = y0 + (g - y0) σ(τ) + b sin²(π τ)``, ``τ = t / T``,
    ``σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵`` (minimum jerk), so the motion starts and
    ends with zero velocity.  ``n_dof`` is 1 or 2.
    """
    if n_dof not in (1, 2):
        raise ValueError(f"synthetic demos have 1 or 2 DoFs, got {n_dof!r}")
    t = np.linspace(0.0, duration, n_samples)
    y0 = np.array([0.0, 0.5])[:n_dof]
    g = np.array([1.0, -0.3])[:n_dof]
    b = np.array([0.3, 0.4])[:n_dof]
    return Demo(t, *_bumped_min_jerk(t, duration, y0, g, b))


def _min_jerk(t: FloatArray, duration: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵`` at ``τ = t / T`` and its time derivatives."""
    tau = t / duration
    sig = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    dsig = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    ddsig = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    return sig, dsig, ddsig


def _bumped_min_jerk(
    t: FloatArray, duration: float, y0: FloatArray, g: FloatArray, b: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``y0 + (g - y0) σ(τ) + b sin²(π τ)`` and its exact time derivatives, each (m, n)."""
    sig, dsig, ddsig = _min_jerk(t, duration)
    w = np.pi / duration
    y = y0 + np.outer(sig, g - y0) + np.outer(np.sin(w * t) ** 2, b)
    dy = np.outer(dsig, g - y0) + np.outer(w * np.sin(2 * w * t), b)
    ddy = np.outer(ddsig, g - y0) + np.outer(2 * w * w * np.cos(2 * w * t), b)
    return y, dy, ddy


def _axis_angle(axis: ArrayLike, angle: ArrayLike) -> FloatArray:
    """Unit quaternions ``[cos(θ/2), sin(θ/2) k]`` (scalar first), shape ``(..., 4)``."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    half = 0.5 * np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * k], axis=-1)


def synthetic_pose_demo(n_samples: int = 201, duration: float = 1.0) -> Demo:
    """A pose demo ``[x, y, z, q_w, q_x, q_y, q_z]`` for variants claiming ``orientation``.

    The position moves like :func:`synthetic_demo` in 3-D; the orientation
    rotates by ``θ(t) = 1.2 σ(τ)`` rad about a fixed axis ``k``:
    ``Q = [cos(θ/2), sin(θ/2) k]``, ``Q̇ = θ̇ dQ/dθ``,
    ``Q̈ = θ̈ dQ/dθ - θ̇² Q / 4`` (exact derivatives, zero velocity at both ends).
    """
    t = np.linspace(0.0, duration, n_samples)
    sig, dsig, ddsig = _min_jerk(t, duration)
    p0, pg = np.array([0.0, 0.5, 0.2]), np.array([1.0, -0.3, 0.4])
    p, dp, ddp = _bumped_min_jerk(t, duration, p0, pg, np.array([0.3, 0.4, -0.2]))
    k = np.array([1.0, 2.0, 2.0]) / 3.0
    theta, dtheta, ddtheta = 1.2 * sig, 1.2 * dsig, 1.2 * ddsig
    q = _axis_angle(k, theta)
    dq_dtheta = 0.5 * np.column_stack([-np.sin(theta / 2), np.outer(np.cos(theta / 2), k)])
    dq = dtheta[:, None] * dq_dtheta
    ddq = ddtheta[:, None] * dq_dtheta - 0.25 * (dtheta**2)[:, None] * q
    return Demo(t, np.hstack([p, q]), np.hstack([dp, dq]), np.hstack([ddp, ddq]))


@dataclass(frozen=True)
class Task:
    """One execution request on a synthetic demo: a new start and a new goal."""

    demo: Demo
    y0: FloatArray
    goal: FloatArray
    other_goal: FloatArray  # for goal changes and leak checks
    via: FloatArray  # (1, n) a via-point off the nominal path
    via_phases: tuple[float, ...] | None  # explicit phases, or None: the variant searches

    @property
    def n(self) -> int:
        return self.demo.n_dof

    @property
    def scale(self) -> float:
        """Motion size ``||g - y0||``."""
        return float(np.linalg.norm(self.goal - self.y0))


def _pose(p: ArrayLike, q: FloatArray) -> FloatArray:
    return np.concatenate([np.asarray(p, dtype=float), q / np.linalg.norm(q)])


def task_for(n_dof: int) -> Task:
    """The execution request on the 1-D, 2-D or pose (7) demo."""
    if n_dof == POSE_DOF:
        demo = synthetic_pose_demo()
        q0, qd = demo.y0[3:], demo.goal[3:]
        y0 = _pose(demo.y0[:3] + 0.1, qt.product(_axis_angle([0, 0, 1], 0.3), q0))
        goal = _pose(demo.goal[:3] + [0.5, 0.3, -0.2], qt.product(_axis_angle([1, 0, 0], 0.4), qd))
        other = _pose(
            demo.goal[:3] + [-0.2, 0.4, 0.1], qt.product(_axis_angle([0, 1, 0], -0.3), qd)
        )
        mid = 0.5 * (y0 + goal)
        scale = float(np.linalg.norm(goal - y0))
        return Task(demo, y0, goal, other, _pose(mid[:3] + 0.2 * scale, mid[3:])[None, :], None)
    demo = synthetic_demo(n_dof)
    y0 = demo.y0 + np.array([0.1, 0.1])[:n_dof]
    goal = demo.goal + np.array([0.5, 0.3])[:n_dof]
    other = demo.goal + np.array([-0.2, 0.4])[:n_dof]
    scale = float(np.linalg.norm(goal - y0))
    if n_dof == 1:
        # any in-range 1-D value is passed trivially: overshoot the goal at phase 0.6
        return Task(demo, y0, goal, other, (goal + 0.25 * (goal - y0))[None, :], (0.6,))
    return Task(demo, y0, goal, other, (0.5 * (y0 + goal) + 0.2 * scale)[None, :], None)
