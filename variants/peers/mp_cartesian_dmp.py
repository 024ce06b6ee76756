"""``mp_cartesian_dmp``: movement_primitives' ``CartesianDMP`` on poses (position + quaternion).

The library's Cartesian DMP (Ude et al. 2014 for the orientation) with its
defaults: the position runs the library's ``DMP`` equation (RK4), the
orientation ``tau^2 w' = alpha_y (beta_y r(g * q^-1) - tau w) + f(z)`` with
``r`` the rotation vector (pytransform3d's compact axis-angle) and the
quaternion advanced by ``q <- exp(dt w) * q`` in Euler sub-steps of the
library's ``int_dt = 1 ms``.  As in ``mp_dmp`` the forcing terms are not
scaled by the start-goal displacement.

Poses are the suite's 7-vectors ``[x, y, z, q_w, q_x, q_y, q_z]``, the
library's convention too.  The library's velocity is ``[p', w]`` (6-vector,
spatial angular velocity), which is the suite's too: the adapter returns
:class:`~dmpbench.variants.pose.data.PoseState` with ``dy = [p', w]`` and
``ddy = [p'', w']``, the accelerations being the library's transformation systems at the
new state, and the quaternion derivatives ``Q'``, ``Q''`` (docs/method-pose.md §1).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..core import quaternion as qt
from ..core.dynamics import substep_limit
from ..interface import FIXED_DURATION, Changes, Demo, FloatArray, State, Variant
from ..pose.data import POSE_DIM, PoseState, as_poses
from . import library_version

#: The library's default number of weights per dimension (``CartesianDMP(n_weights_per_dim=10)``).
LIBRARY_N_WEIGHTS = 10


class MPCartesianDMP(Variant):
    """movement_primitives ``CartesianDMP`` behind the variant interface (pose scenarios).

    Parameters
    ----------
    n_weights_per_dim : int
        Kernels per DoF (the library's default, 10, unless a scenario fixes it).
    """

    name = "mp_cartesian_dmp"
    label = f"movement_primitives {library_version('movement-primitives')} CartesianDMP"
    basis_parameter = "n_weights_per_dim"
    capabilities = frozenset({"online_goal", "orientation"})
    requires: ClassVar[frozenset[str]] = frozenset({"orientation"})
    stopping = FIXED_DURATION

    def __init__(self, n_weights_per_dim: int = LIBRARY_N_WEIGHTS) -> None:
        super().__init__()
        self.n_weights_per_dim = int(n_weights_per_dim)
        self._dmp: Any = None

    # ------------------------------------------------------------ validation
    def _normalize_point(
        self, value: FloatArray, name: str, start: FloatArray | None
    ) -> FloatArray:
        """A pose 7-vector (unit quaternion); a goal's is sign-aligned with the start's."""
        return as_poses(value, name, ref=None if start is None else start[3:])

    # ---------------------------------------------------------------- hooks
    def _fit(self, demo: Demo) -> None:
        if demo.n_dof != POSE_DIM:
            raise ValueError(f"pose demo must have y of shape (m, 7), got n = {demo.n_dof}")
        from movement_primitives.dmp import CartesianDMP

        T = demo.t - demo.t[0]
        Y = np.array(demo.y, dtype=float)
        Y[:, 3:] = qt.unwrap(qt.normalize(Y[:, 3:]))
        dmp = CartesianDMP(execution_time=float(T[-1]), n_weights_per_dim=self.n_weights_per_dim)
        dmp.imitate(T, Y)
        self._dmp = dmp

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        dmp = self._dmp
        dmp.execution_time_ = duration  # rebuilds both forcing terms for tau, weights kept
        dmp.configure(t=0.0, start_y=y0.copy(), goal_y=goal.copy())
        dmp.reset()
        self._y, self._v = y0.copy(), np.zeros(6)
        return self._make_state(0.0)

    def _step_limit(self) -> float:
        """At most ``MAX_SUBSTEPS`` of the library's ``int_dt`` sub-steps (0.1 ms each)."""
        return substep_limit(float(self._dmp.int_dt))

    def _accelerations(self, t: float) -> FloatArray:
        """``[p'', w']`` of the library's transformation systems at the current state."""
        import pytransform3d.rotations as pr

        dmp = self._dmp
        tau = dmp.execution_time_
        a, b = dmp.alpha_y, dmp.beta_y
        fp = np.asarray(dmp.forcing_term_pos(t), dtype=float).reshape(-1)
        fr = np.asarray(dmp.forcing_term_rot(t), dtype=float).reshape(-1)
        ep = dmp.goal_y[:3] - self._y[:3]
        er = pr.compact_axis_angle_from_quaternion(
            pr.concatenate_quaternions(dmp.goal_y[3:], pr.q_conj(self._y[3:]))
        )
        acc_p = a[:3] * (b[:3] * ep - tau * self._v[:3]) + fp
        acc_r = a[3:] * (b[3:] * er - tau * self._v[3:]) + fr
        return np.concatenate([acc_p, acc_r]) / tau**2

    def _make_state(self, t: float) -> PoseState:
        acc = self._accelerations(t)
        dq, ddq = qt.quat_derivatives(self._y[3:], self._v[3:], acc[3:])
        return PoseState(
            t, t / self._dmp.execution_time_, self._y.copy(), self._v.copy(), acc, dq=dq, ddq=ddq
        )

    def _step(self, dt: float, changes: Changes) -> State:
        dmp = self._dmp
        if changes.goal is not None:
            dmp.configure(goal_y=changes.goal.copy())
        dmp.dt_ = dt
        y, v = dmp.step(self._y, self._v)
        self._y, self._v = np.asarray(y, dtype=float), np.asarray(v, dtype=float)
        return self._make_state(float(dmp.t))


class MPCartesianDMPDefaults(MPCartesianDMP):
    """``mp_cartesian_dmp`` as the library ships it: ``CartesianDMP`` with 10 weights per dimension.

    A labelled, unranked entry (:func:`dmpbench.variants.registry.is_ranked`): the
    scenarios do not hand it the grid's basis size, so it runs as the library ships.
    """

    name = "mp_cartesian_dmp@defaults"
    label = f"{MPCartesianDMP.label} (library defaults)"
