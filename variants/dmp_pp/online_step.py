"""DMP++'s online integration and its regular cycle (docs/method.md §5.9-§5.11).

:meth:`OnlineStep._advance` integrates eq. (1) with the current weights (Euler and phase
steps, :func:`~dmpbench.variants.compiled.dmp_pp_cycle.advance`), or outputs the reference
in the reference execution.  :meth:`OnlineStep._regular_moved` and
:meth:`OnlineStep._regular_step` are the online execution's common cycle (a moved goal or
none; no measurement, no via-point change, no ledger) as the variant's regular step:
:meth:`Variant.step <dmpbench.variants.interface.Variant.step>` calls them through a
:class:`~dmpbench.variants.state_pool.MethodStep`, without ``_step``, ``Changes`` or a
method lookup on the instance (docs/performance.md §4.1).  They read the execution's
arrays from the instance at every call, so a replaced array (a retime, a via-point event,
a new execution) is the one the next cycle uses.
"""

from __future__ import annotations

from ..compiled.dmp_pp_cycle import CFG, NEEDS_RETIME, advance, kernel_rows
from ..interface import NO_CHANGES, FloatArray, State
from .state_constraints import StateConstraints

__all__ = ["OnlineStep"]

#: The time's entry of ``cfg``.
_T = CFG.t


class OnlineStep(StateConstraints):
    """The integration of DMP++'s execution and its regular cycle."""

    def _reference_now(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(y_s, y_s', y_s'')`` at the current phase with the current weights."""
        ph = self._phase
        R = self._cur @ self.W  # f, f', f'' in weight space
        if self._identity_scaling:
            ys = R[0] + self._offset
            dR, ddR = R[1], R[2]
        else:
            R = R @ self._KsT
            ys = R[0] + self._offset
            dR, ddR = R[1], R[2]
        return ys, dR * ph.sdot, ddR * (ph.sdot * ph.sdot) + dR * ph.sddot

    def _advance(self, dt: float) -> State:
        """Eq. (1) with the updated weights, then Euler and phase steps (docs/method.md §5.11).

        Online (and reversing): :func:`~.dmp_pp_cycle.advance`.  The reference
        execution outputs the reference at ``s = t/T_f``.
        """
        ph = self._phase
        cfg = self._cfg
        if self.execution == "reference" and not self._reversing:
            ph.step(dt)
            cfg[_T] += dt
            kernel_rows(self._kern, cfg, ph.s)
            ys, dys, ddys = self._reference_now()
            self._y[:], self._dy[:] = ys, dys
            return State(float(cfg[_T]), ph.s, ys.copy(), dys.copy(), ddys)
        pool = self._pool
        state = pool.take(0.0, 0.0)
        advance(
            self.W,
            self._kern,
            self._vec,
            cfg,
            ph.x,
            pool.rows,
            self._acc_valid,
            dt,
        )
        self._acc_valid = True  # applied at the next step unless W changes
        state.t = cfg.item(_T)
        state.s = ph.x.item(0)
        return state

    def _regular_moved(self, dt: float, goal: FloatArray) -> State | None:
        """The regular cycle after a goal move: ``_step``'s online path for that change alone.

        The state constraints, the goal (the paper's update, or a re-timed remainder:
        docs/method.md §5.13), eq. (1), Euler and phase, in one compiled call
        (:meth:`~.cycle_pool.CyclePool.cycle`).  None, with nothing changed, while a
        measured state waits for the cycle: then ``Variant.step`` calls ``_step``.
        """
        if self._measured is not None:
            return None
        state = self._pool.cycle(
            self.W,
            self.P,
            self._kern,
            self._vec,
            self._cfg,
            self._phase.x,
            goal,
            self._acc_valid,
            dt,
        )
        if state is None:  # the goal change needs a retime (its warnings name Variant.step)
            self._after_goal_change(NEEDS_RETIME)
            return self._advance(dt)
        self._acc_valid = True
        return state

    def _regular_step(self, dt: float) -> State:
        """The regular cycle without a goal move (:meth:`_regular_moved`'s; never re-timed)."""
        if self._measured is not None:  # the hook's cycle applies it
            return self._step(dt, NO_CHANGES)
        state = self._pool.cycle(
            self.W,
            self.P,
            self._kern,
            self._vec,
            self._cfg,
            self._phase.x,
            None,
            self._acc_valid,
            dt,
        )
        assert state is not None  # only a goal move can need a retime
        self._acc_valid = True
        return state
