"""DMP++'s current-state constraints in Python, and the measured robot state.

docs/method.md §5.9: the pieces of the compiled cycle for the modes that need Python
between them (the constraint ledger, a measured state, via-point groups added in the
same cycle), and the robot-state adaptation (``adapt_to_state=True``): the measured
position and velocity replace the reference's own unless they are close to it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..compiled.dmp_pp_cycle import remember_phase, state_rows, state_update
from ..interface import FloatArray, as_vector
from .goal_change import GoalChange

__all__ = ["StateConstraints"]


class StateConstraints(GoalChange):
    """The interpreted DMP++ cycle (ledger, measured state) and the measured-state input."""

    def _cycle_update(self, goal: FloatArray | None) -> None:
        """docs/method.md §5.9 / eqs. (12)-(15): downdate the old target, add state and new target.

        Current-state constraints (11e): position and velocity at the current
        ``(s, sdot)`` and acceleration at the previous ``(s_prev, sdot_prev, 0)``,
        valued with the current weights (or the measured state, when adapting).
        The pieces of :func:`~.dmp_pp_cycle.online_cycle`, for the modes that need
        Python between them (the ledger, the measured state, groups added).
        """
        x = self._phase.x
        keys = None
        if self._ledger is not None:
            k = self._n_state
            keys = [("state_p", k), ("state_v", k), ("state_a", k)]
        self._n_state += 1
        if self._measured is not None:
            state_rows(self._kern, x, self._cfg)
            H = self._state_H()
            Z = H.T @ self.W
            self._use_measured_state(Z)
            self._apply(H, Z, self._r_state, keys)
        else:
            # Valued with the current weights W_{i-1}, the constraints have zero
            # residual: eq. (14a) leaves W unchanged and only P shrinks (eq. (14b)).
            info = state_update(self.P, self._kern, self._cfg, x)
            if info != 0:
                raise np.linalg.LinAlgError(
                    f"singular innovation matrix S in the RLS update (info={info})"
                )
            if keys is not None:
                H = self._state_H()
                self._record(H, H.T @ self.W, self._r_state, keys)
        remember_phase(self._kern, x, self._cfg)
        if goal is not None:
            # After the state constraints (batches commute: Theorems 2, 5), so the
            # rank-1 replacement uses the final P_i.
            self._change_goal(goal)

    def _use_measured_state(self, Z: FloatArray) -> None:
        """Replace the reference's own p, v by the measured state unless they are close."""
        assert self._measured is not None
        y_m, dy_m = self._measured
        self._measured = None
        if np.linalg.norm(self._from_weight_space(Z[0]) - y_m) >= 5e-4:
            Z[0] = self._to_weight_space(y_m)
        vw = dy_m @ self._KsinvT
        if np.linalg.norm((Z[1] - vw) @ self._KsT) >= 1e-3:
            Z[1] = vw

    def set_measured_state(self, y: ArrayLike, dy: ArrayLike) -> None:
        """Give the robot's measured state for the next cycle's current-state constraints.

        Only used with ``adapt_to_state=True`` (docs/method.md §5.9 step 1, optional mode):
        the measured values replace the reference's own unless they are within
        5e-4 (position) / 1e-3 (velocity) of it.
        """
        if not self.adapt_to_state:
            raise RuntimeError(
                "construct DMPPlusPlus(adapt_to_state=True) to adapt to the robot state"
            )
        self._require_started()
        n = self.n_dof
        self._measured = (as_vector(y, "measured y", n), as_vector(dy, "measured dy", n))

    def _measure(self, y: FloatArray, dy: FloatArray | None) -> None:
        """A closed-loop step's measurement, as :meth:`set_measured_state` (``adapt_to_state``).

        Without a measured velocity the velocity of the current state stands in
        (so only the position constraint can change).  The reference execution
        and a reverse motion have no state constraints: they ignore it.
        """
        if self.execution != "online" or self._reversing:
            return
        self.set_measured_state(y, self.state.dy if dy is None else dy)
