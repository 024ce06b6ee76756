"""DMP++'s online control cycle in one Python frame: a pooled state and the compiled call.

A DMP++ instance holds far more attributes than CPython shares dictionary keys for,
so a method loaded from it takes the generic lookup (about 450 instructions) on every
call; a slotted pool does not.  :meth:`CyclePool.cycle` is :meth:`StatePool.take
<dmpbench.variants.state_pool.StatePool.take>` and the call of
:func:`~dmpbench.variants.compiled.dmp_pp_cycle.online_cycle` in one frame, reading
the execution's arrays as arguments (they are replaced on a retime or a new
execution, so the pool keeps no reference of its own to them).  The variant's regular
cycle (:class:`~dmpbench.variants.dmp_pp.online_step.OnlineStep`) calls it.
"""

from __future__ import annotations

import sys

import numpy as np

from ..compiled.dmp_pp_cycle import CFG, NEEDS_RETIME, online_cycle
from ..compiled.entry_points import NativeCall
from ..core.inputs import FloatArray
from ..data import State
from ..state_pool import StatePool, new_entry

_refcount = sys.getrefcount

#: The whole regular cycle, called as machine code without the dispatcher's type lookup (its
#: arguments are the execution's own arrays:
#: :class:`~dmpbench.variants.compiled.entry_points.NativeCall`).
ONLINE_CYCLE = NativeCall(online_cycle)
#: ``goal`` of :func:`~dmpbench.variants.compiled.dmp_pp_cycle.online_cycle` when it did not move.
_NO_GOAL = np.zeros(0)
#: The time's entry of ``cfg``.
_T = CFG.t


class CyclePool(StatePool):
    """The states of DMP++'s steps, and its online cycle written into them.

    Parameters
    ----------
    n : int
        Entries of ``y, dy, ddy``.
    """

    __slots__ = ()

    def __reduce__(self) -> tuple[type[CyclePool], tuple[int]]:
        return (CyclePool, (self._n,))

    def cycle(
        self,
        W: FloatArray,
        P: FloatArray,
        kern: FloatArray,
        vec: FloatArray,
        cfg: FloatArray,
        x: FloatArray,
        goal: FloatArray | None,
        acc_valid: bool,
        dt: float,
    ) -> State | None:
        """One online cycle: state constraints, goal, eq. (1), Euler, phase.

        The arguments are :func:`~dmpbench.variants.compiled.dmp_pp_cycle.online_cycle`'s
        (the execution's own arrays); ``goal`` is a float64 ``(n,)`` array of
        :meth:`Variant.set_goal <dmpbench.variants.interface.Variant.set_goal>` (or
        None).  The reuse rule is :meth:`StatePool.take`'s (the same expression, inline).

        Returns
        -------
        State or None
            The new state, or None when the goal change needs a retime (state
            constraints applied, goal not applied, not advanced).

        Raises
        ------
        numpy.linalg.LinAlgError
            For a singular innovation matrix in the state constraints' update.
        """
        entry = self._older
        self._older = self._newer
        state, rows, y, dy, ddy = entry
        if (_refcount(state), _refcount(rows), _refcount(y), _refcount(dy), _refcount(ddy)) != (
            self._unshared
        ):
            entry = new_entry(self._n)
            state, rows = entry[0], entry[1]
        self._newer = entry
        self.rows = rows
        call = ONLINE_CYCLE.call  # an attribute, not a method: load it, then call it
        status = call(
            W, P, kern, vec, cfg, x, _NO_GOAL if goal is None else goal, rows, acc_valid, dt
        )
        if status:
            if status == NEEDS_RETIME:
                return None
            raise np.linalg.LinAlgError(
                f"singular innovation matrix S in the RLS update (info={-status})"
            )
        state.t = cfg.item(_T)
        state.s = x.item(0)
        return state
