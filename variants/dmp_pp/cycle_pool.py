"""DMP++'s online control cycle in one Python frame: a pooled state and the compiled call.

A DMP++ instance holds far more attributes than CPython shares dictionary keys for,
so a method loaded from it takes the generic lookup (about 450 instructions) on every
call; a slotted pool does not.  :meth:`CyclePool.cycle` is :meth:`StatePool.take
<dmpbench.variants.state_pool.StatePool.take>` and the call of
:func:`~dmpbench.variants.compiled.dmp_pp_cycle.online_cycle` in one frame, with the
execution's arrays as arguments.  :meth:`CyclePool.moved` and :meth:`CyclePool.step` are
the same cycle as the variant's regular step (:class:`~dmpbench.variants.state_pool.RegularStep`),
which :meth:`Variant.step <dmpbench.variants.interface.Variant.step>` calls directly for
a moved goal or none, without ``_step``, ``Changes`` or the method lookups on the variant
(docs/performance.md §4.1).  They read the arrays from the variant at each call (its
instance attributes load through a cached dictionary hint): the arrays are replaced on a
retime or a new execution, so the pool keeps no reference of its own to them, and no
replacement can leave it behind.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from ..compiled.dmp_pp_cycle import CFG, NEEDS_RETIME, online_cycle
from ..compiled.entry_points import NativeCall
from ..core.inputs import FloatArray
from ..data import NO_CHANGES, State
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


def _singular(status: int) -> np.linalg.LinAlgError:
    return np.linalg.LinAlgError(f"singular innovation matrix S in the RLS update (info={-status})")


class CyclePool(StatePool):
    """The states of DMP++'s steps, and its online cycle written into them.

    Parameters
    ----------
    n : int
        Entries of ``y, dy, ddy``.
    owner : DMPPlusPlus, optional
        The variant whose regular step this is (:meth:`moved`, :meth:`step`).
    limit : float
        The longest ``dt`` of a regular step.

    Attributes
    ----------
    limit : float
        :attr:`Variant.max_step <dmpbench.variants.interface.Variant.max_step>`, set by
        the variant (0 before).

    Notes
    -----
    A copy or a pickle of the pool is a new pool (no state handed out yet) of the copied
    owner, with the same limit.
    """

    __slots__ = ("limit", "owner")

    def __init__(self, n: int, owner: Any = None, limit: float = 0.0) -> None:
        super().__init__(n)
        self.owner, self.limit = owner, limit

    def __reduce__(self) -> tuple[type[CyclePool], tuple[int, Any, float]]:  # type: ignore[override]
        return (CyclePool, (self._n, self.owner, self.limit))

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
            raise _singular(status)
        state.t = cfg.item(_T)
        state.s = x.item(0)
        return state

    def moved(self, dt: float, goal: FloatArray) -> State | None:
        """The owner's regular cycle with the goal moved to ``goal`` (a private ``(n,)`` copy).

        :meth:`cycle` on the owner's arrays, read at this call, and what its ``_step``
        does after it: a goal change the paper's update cannot follow re-times the
        remainder, then steps (docs/method.md §5.13).  None, with nothing changed, while a
        measured state waits for the cycle: that takes ``_step``.  Written out as
        :meth:`cycle` is (one frame).

        Raises
        ------
        numpy.linalg.LinAlgError
            For a singular innovation matrix in the state constraints' update.
        """
        v = self.owner
        if v._measured is not None:
            return None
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
        cfg, x = v._cfg, v._phase.x
        call = ONLINE_CYCLE.call
        status = call(v.W, v.P, v._kern, v._vec, cfg, x, goal, rows, v._acc_valid, dt)
        if status:
            if status != NEEDS_RETIME:
                raise _singular(status)
            v._after_goal_change(NEEDS_RETIME)  # its warnings name Variant.step, as from _step
            new: State = v._advance(dt)
            return new
        v._acc_valid = True
        state.t = cfg.item(_T)
        state.s = x.item(0)
        return state

    def step(self, dt: float) -> State:
        """The owner's regular cycle without a goal move (:meth:`moved`; never re-timed)."""
        state = self.moved(dt, _NO_GOAL)
        if state is None:  # a measured state waits: the hook's cycle applies it
            new: State = self.owner._step(dt, NO_CHANGES)
            return new
        return state
