"""``LinearInterpolation``: a straight line from start to goal with a minimum-jerk time law.

The crudest honest baseline: it learns nothing from the demo (only its number
of DoFs), so it shows what the learned variants add.  From ``(y0, 0, 0)`` at
``t = 0`` to ``(g, 0, 0)`` at ``t = T`` it follows the quintic

    y(t) = y0 + (g - y0) σ(t/T),   σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵      (Flash & Hogan 1985)

and rests at ``g`` afterwards.  A goal change at time ``t_c`` re-plans the
quintic that matches the current position, velocity and acceleration at
``t_c`` and reaches the new goal at rest after ``max(T - t_c, ρ T)``
(``ρ = replan_fraction``), so the motion stays C² through goal changes.
"""

from __future__ import annotations

import numpy as np
from dmpbench.variants import Changes, Demo, FloatArray, State, Variant


def quintic(p0: FloatArray, v0: FloatArray, a0: FloatArray, pf: FloatArray, T: float) -> FloatArray:
    """Coefficients ``c (6, n)`` of ``y(τ) = Σ_k c_k τ^k`` from ``(p0, v0, a0)`` to ``(pf, 0, 0)``.

    The unique quintic meeting position, velocity and acceleration at both
    ends of ``[0, T]`` (zero velocity and acceleration at ``T``).
    """
    d = pf - p0
    c3 = (20 * d - 12 * v0 * T - 3 * a0 * T**2) / (2 * T**3)
    c4 = (-30 * d + 16 * v0 * T + 3 * a0 * T**2) / (2 * T**4)
    c5 = (12 * d - 6 * v0 * T - a0 * T**2) / (2 * T**5)
    return np.vstack([p0, v0, a0 / 2, c3, c4, c5])


class LinearInterpolation(Variant):
    """Minimum-jerk straight line to the goal, re-planned on goal changes.

    Parameters
    ----------
    replan_fraction : float
        After a goal change the new segment lasts at least this fraction of
        the commanded duration (``0 < ρ <= 1``; 0.2).
    """

    name = "linear"
    label = "Min-jerk line"
    capabilities = frozenset({"online_goal"})

    def __init__(self, replan_fraction: float = 0.2) -> None:
        super().__init__()
        if not 0.0 < replan_fraction <= 1.0:
            raise ValueError(f"replan_fraction must be in (0, 1], got {replan_fraction!r}")
        self.replan_fraction = float(replan_fraction)  # read back by get_params()

    def _fit(self, demo: Demo) -> None:
        """Nothing to learn: the baseline uses only ``demo.n_dof`` (checked by ``start``)."""

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._t = 0.0
        zeros = np.zeros_like(y0)
        self._plan(0.0, y0, zeros, zeros, goal, duration)
        return self._sample()

    def _plan(
        self, t0: float, p0: FloatArray, v0: FloatArray, a0: FloatArray, pf: FloatArray, T: float
    ) -> None:
        self._t0, self._T, self._pf = t0, T, pf.copy()
        self._c = quintic(p0, v0, a0, pf, T)
        # derivative coefficients, computed once per plan (not per step)
        k = np.arange(6.0)[:, None]
        self._dc = (k * self._c)[1:]
        self._ddc = (k[1:] * self._dc)[1:]

    def _sample(self) -> State:
        tau = self._t - self._t0
        s = min(self._t / self._duration, 1.0)
        if tau >= self._T:
            zeros = np.zeros_like(self._pf)
            return State(self._t, s, self._pf.copy(), zeros, zeros.copy())
        p = tau ** np.arange(6.0)
        y = p @ self._c
        dy = p[:5] @ self._dc
        ddy = p[:4] @ self._ddc
        return State(self._t, s, y, dy, ddy)

    def _step(self, dt: float, changes: Changes) -> State:
        if changes.goal is not None:
            st = self.state
            remaining = max(self._duration - st.t, self.replan_fraction * self._duration)
            self._plan(st.t, st.y, st.dy, st.ddy, changes.goal, remaining)
        self._t += dt
        return self._sample()
