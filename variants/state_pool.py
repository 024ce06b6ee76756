"""States for a variant's steps without a new :class:`State` and three new arrays per step.

A step hands out a :class:`~dmpbench.variants.data.State` whose ``y, dy, ddy`` are
the rows of one ``(3, n)`` array that the compiled step writes.  Making the state and
the arrays costs more instructions than a classical DMP's whole compiled step
(docs/performance.md §4), so :class:`StatePool` reuses the state handed out two steps
ago when nothing else can reach it any more: no other reference to the state, to its
arrays or to a view of them (every view of the rows holds a reference to the rows).
A state anyone still holds, a ``state.y`` kept on its own, or a slice of it, is never
written again: the pool then makes a new one.  The two states in turn cover a loop
that keeps the last state in a variable (``state = v.step(dt)``) as well as one that
drops it.  Weak references to the arrays do not count as holding them.
"""

from __future__ import annotations

import sys

import numpy as np

from .core.inputs import FloatArray
from .data import State

_refcount = sys.getrefcount

#: Reuse is decided by reference counts, whose meaning is CPython's: only on CPython with
#: the GIL, in the versions whose counting the tests cover (3.11-3.13; 3.14 borrows
#: references on the stack), else every step gets a new state.
REUSE = (
    sys.implementation.name == "cpython"
    and (3, 11) <= sys.version_info[:2] <= (3, 13)
    and bool(getattr(sys, "_is_gil_enabled", lambda: True)())
)

#: One state of the pool: the state, its rows (3, n) and the rows' views ``y, dy, ddy``.
_Entry = tuple[State, FloatArray, FloatArray, FloatArray, FloatArray]


def _counts(entry: _Entry) -> tuple[int, ...]:
    """The reference counts of an entry's objects, as :meth:`StatePool.take` counts them.

    The expression is :meth:`StatePool.take`'s own, so that the interpreter's references
    are the same in both: :class:`StatePool` compares what ``take`` counts with the counts
    of an entry it has just made, and equal counts mean that nothing outside the pool
    refers to them.
    """
    return (
        _refcount(entry[0]),
        _refcount(entry[1]),
        _refcount(entry[2]),
        _refcount(entry[3]),
        _refcount(entry[4]),
    )


def _entry(n: int) -> _Entry:
    rows = np.empty((3, n))
    y, dy, ddy = rows[0], rows[1], rows[2]
    return State(0.0, 0.0, y, dy, ddy), rows, y, dy, ddy


class StatePool:
    """The states of a variant's steps, each reused once nothing else refers to it.

    Parameters
    ----------
    n : int
        Entries of ``y, dy, ddy``.

    Attributes
    ----------
    rows : numpy.ndarray, shape (3, n)
        The rows of the state :meth:`take` returned last (C-contiguous): write
        ``y, dy, ddy`` into them before handing the state out.

    Notes
    -----
    A copy or a pickle of the pool is a new, empty pool: a deep copy of a view is no
    view of the copied rows.
    """

    __slots__ = ("_entries", "_k", "_n", "_unshared", "rows")

    def __init__(self, n: int) -> None:
        self._n = n
        self._entries = [_entry(n), _entry(n)]
        self._k = 0
        self._unshared = _counts(self._entries[0])
        self.rows: FloatArray = self._entries[0][1]

    def __reduce__(self) -> tuple[type[StatePool], tuple[int]]:
        return (StatePool, (self._n,))

    def take(self, t: float, s: float) -> State:
        """A state at time ``t`` and phase ``s`` whose arrays are the rows :attr:`rows`.

        The state of two calls ago when nothing else refers to it (its arrays keep
        their old values until the caller writes :attr:`rows`), else a new one.
        """
        k = self._k = 1 - self._k
        entries = self._entries
        entry = entries[k]
        # _counts(entry), inline: a replaced array of the state, too, changes a count
        if (
            _refcount(entry[0]),
            _refcount(entry[1]),
            _refcount(entry[2]),
            _refcount(entry[3]),
            _refcount(entry[4]),
        ) != self._unshared or not REUSE:
            entry = entries[k] = _entry(self._n)
        state = entry[0]
        state.t = t
        state.s = s
        self.rows = entry[1]
        return state
