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

:class:`PooledStep` is a pool that also makes the regular step of a compiled variant:
one call of its machine code writing the rows of the pooled state, in one Python frame;
:class:`AddressedPooledStep` passes the compiled step the rows' address instead (VMP).
:class:`RegularStep` is what :meth:`Variant.step
<dmpbench.variants.interface.Variant.step>` calls for such a step.
:func:`per_class_copy` gives each variant class its own copy of :meth:`Variant.step
<dmpbench.variants.interface.Variant.step>`, so that the interpreter specializes its
attribute loads for that class alone.
"""

from __future__ import annotations

import functools
import sys
import types
from collections.abc import Callable
from typing import Any, Protocol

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


class RegularStep(Protocol):
    """A variant's regular step: what :meth:`Variant.step
    <dmpbench.variants.interface.Variant.step>` calls instead of the ``_step`` hook when no
    measurement and no via-point change is given.

    ``limit`` is the longest ``dt`` it takes (:attr:`Variant.max_step
    <dmpbench.variants.interface.Variant.max_step>`); ``step(variant, dt)`` advances
    ``variant`` by ``dt``; ``moved(variant, dt, goal)`` does so after moving the goal to
    ``goal`` (a private float64 ``(n,)`` array), or returns None without changing anything
    when moved goals take the hook (:class:`PooledStep`).  The variant is an argument, not
    an attribute: the variant holds its regular step, which then holds no reference back
    (the variant is freed with its last reference, not by the cyclic collector).
    """

    limit: float

    def step(self, variant: Any, dt: float) -> State: ...  # pragma: no cover - protocol

    def moved(
        self, variant: Any, dt: float, goal: FloatArray
    ) -> State | None: ...  # pragma: no cover


class MethodStep:
    """A :class:`RegularStep` made of two methods of a variant's class, called with it.

    A method loaded from an instance with more attributes than CPython shares dictionary
    keys for takes the generic lookup (about 450 instructions); a function kept in a slot
    is called without it (``run.step(variant, dt)``), and its frame reads the instance's
    own attributes.

    Parameters
    ----------
    step : callable
        ``step(variant, dt) -> State``.
    moved : callable
        ``moved(variant, dt, goal) -> State | None`` (:class:`RegularStep`).
    limit : float
        The longest ``dt`` (set by the variant, 0 before).
    """

    __slots__ = ("limit", "moved", "step")

    def __init__(
        self,
        step: Callable[[Any, float], State],
        moved: Callable[[Any, float, FloatArray], State | None],
        limit: float = 0.0,
    ) -> None:
        self.step, self.moved, self.limit = step, moved, limit

    def __reduce__(self) -> tuple[type[MethodStep], tuple[Any, ...]]:
        return (MethodStep, (self.step, self.moved, self.limit))


def hook_replaced(variant: object, own: Callable[..., Any], name: str = "_step") -> bool:
    """Whether the hook ``name`` that runs for ``variant`` is another than ``own``.

    ``own`` is the function the variant's family defines (recorded when its module is
    imported): the hook is replaced by one set on the instance, by a subclass's override,
    or by a patch of a class (``unittest.mock.patch.object``).  A variant whose regular
    step skips its ``_step`` (:class:`PooledStep`, :class:`MethodStep`) takes that
    shortcut only when the hook is its own (docs/plugins.md §2).  Read when an execution
    starts: the regular steps of an execution under way keep the decision.
    """
    return name in vars(variant) or getattr(type(variant), name) is not own


def per_class_copy(function: Callable[..., Any]) -> Callable[..., Any]:
    """A new function with a copy of ``function``'s code: the same behaviour, its own caches.

    CPython 3.11+ specializes an attribute load for the one type it saw, in the inline
    caches of the *code object* (shared by every function object made from it), and falls
    back to the generic lookup (about 240 instructions per load) for 53 calls after
    another type used it.  A step shared by every variant class therefore costs more in a
    loop that follows another class's (docs/performance.md §4); a class that calls its own
    copy keeps its specializations.  The copy's name, docstring, signature, defaults and
    globals are ``function``'s (:func:`functools.update_wrapper`; ``__wrapped__`` is
    ``function``).

    Parameters
    ----------
    function : function
        A plain Python function (no closure of its own: its ``__closure__`` is shared).

    Returns
    -------
    function
        The copy, whose ``__code__`` is a new code object equal to ``function.__code__``.
    """
    if not isinstance(function, types.FunctionType):
        raise TypeError(f"per_class_copy needs a Python function, got {type(function).__name__}")
    code = function.__code__.replace()  # a new code object: its own inline caches
    copy = types.FunctionType(
        code, function.__globals__, function.__name__, function.__defaults__, function.__closure__
    )
    copy.__kwdefaults__ = function.__kwdefaults__
    copy.__per_class_copy_of__ = function  # type: ignore[attr-defined]
    return functools.update_wrapper(copy, function)


def copied_from(function: Callable[..., Any]) -> Callable[..., Any]:
    """The function ``function`` is a :func:`per_class_copy` of, else ``function`` itself.

    Only the copies count: a decorator's wrapper (``functools.wraps``) is not a copy.
    """
    return getattr(function, "__per_class_copy_of__", function)


def _counts(entry: _Entry) -> tuple[int, ...]:
    """The reference counts of an entry's objects, as :meth:`StatePool.take` counts them.

    The expression is :meth:`StatePool.take`'s own, so that the interpreter's references
    are the same in both: :class:`StatePool` compares what ``take`` counts with the counts
    of an entry it has just made, and equal counts mean that nothing outside the pool
    refers to them.  (Five calls in one expression cost less than ``tuple(map(...))``.)
    """
    state, rows, y, dy, ddy = entry  # the locals of take(): one reference more each
    return (_refcount(state), _refcount(rows), _refcount(y), _refcount(dy), _refcount(ddy))


def _entry(n: int) -> _Entry:
    rows = np.empty((3, n))
    y, dy, ddy = rows[0], rows[1], rows[2]
    return State(0.0, 0.0, y, dy, ddy), rows, y, dy, ddy


def new_entry(n: int) -> _Entry:
    """A new entry of a pool: a state of ``n`` entries, its rows ``(3, n)`` and their views.

    For a pool that inlines :meth:`StatePool.take` in a step of its own (as
    :meth:`PooledStep.step` does).
    """
    return _entry(n)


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

    __slots__ = ("_n", "_newer", "_older", "_unshared", "rows")

    def __init__(self, n: int) -> None:
        self._n = n
        # the entries of the state handed out two takes ago and of the last one
        self._older, self._newer = _entry(n), _entry(n)
        # without trusted counts no tuple of counts equals (): every take makes a new state
        self._unshared = _counts(self._older) if REUSE else ()
        self.rows: FloatArray = self._newer[1]

    def __reduce__(self) -> tuple[type[StatePool], tuple[int]]:
        return (StatePool, (self._n,))

    def take(self, t: float, s: float) -> State:
        """A state at time ``t`` and phase ``s`` whose arrays are the rows :attr:`rows`.

        The state of two calls ago when nothing else refers to it (its arrays keep
        their old values until the caller writes :attr:`rows`), else a new one.
        """
        entry = self._older
        self._older = self._newer
        # _counts(entry), inline: a replaced array of the state, too, changes a count
        state, rows, y, dy, ddy = entry
        if (_refcount(state), _refcount(rows), _refcount(y), _refcount(dy), _refcount(ddy)) != (
            self._unshared
        ):
            entry = _entry(self._n)
            state, rows = entry[0], entry[1]
        self._newer = entry
        state.t = t
        state.s = s
        self.rows = rows
        return state


class PooledStep(StatePool):
    """A variant's regular step: one compiled call writes the rows of a pooled state.

    :meth:`step` is :meth:`StatePool.take` and the call in one frame, touching only
    this object's attributes, so that its cost does not depend on the variant
    (docs/performance.md §4).  The compiled function is called as
    ``s = native.call(a, rows, dt)``: it advances the execution held by the packed
    vector ``a`` by ``dt``, writes ``y, dy, ddy`` into ``rows`` (3, n) and returns the
    phase at the end of the step.  ``rows`` is an array of its own (it owns its data),
    not a view: its reference count is what tells the pool that no view of it is held.

    Parameters
    ----------
    n : int
        Entries of ``y, dy, ddy``.
    native : NativeCall
        The compiled step (:class:`~dmpbench.variants.compiled.entry_points.NativeCall`).
    a : numpy.ndarray or int
        Its first argument: the execution's own packed C-contiguous float64 vector (or
        its address, for a step that takes addresses: :class:`AddressedPooledStep`).  A
        variant that replaces it (a re-packed via-point list) assigns the new one.
    t : float
        The time of the execution's current state [s].

    Attributes
    ----------
    t : float
        The time of the last state :meth:`step` returned (advanced by ``dt`` per step).
    limit : float
        The longest ``dt`` of a step: :attr:`Variant.max_step
        <dmpbench.variants.interface.Variant.max_step>`, set by the variant (0 before).
    """

    __slots__ = ("_call", "a", "limit", "native", "t")

    def __init__(
        self, n: int, native: Any, a: FloatArray | int, t: float = 0.0, limit: float = 0.0
    ) -> None:
        super().__init__(n)
        self.native, self.a, self.t, self.limit = native, a, t, limit
        self._call = native.call  # resolved by the variant before it makes its PooledStep

    def __reduce__(self) -> tuple[type[PooledStep], tuple[Any, ...]]:  # type: ignore[override]
        return (PooledStep, (self._n, self.native, self.a, self.t, self.limit))

    def step(self, variant: object, dt: float) -> State:
        """The state ``dt`` after the last one: a reused or new state, written by the call.

        ``variant`` (:class:`RegularStep`'s argument) is not used: the call advances the
        execution of :attr:`a`.

        The reuse rule is :meth:`StatePool.take`'s (the same expression, inline);
        :attr:`rows` is left as :meth:`take` set it (the call writes the state's own).
        """
        entry = self._older
        self._older = self._newer
        state, rows, y, dy, ddy = entry
        if (_refcount(state), _refcount(rows), _refcount(y), _refcount(dy), _refcount(ddy)) != (
            self._unshared
        ):
            entry = _entry(self._n)
            state, rows = entry[0], entry[1]
        self._newer = entry
        call = self._call  # an attribute, not a method: load it, then call it
        state.s = call(self.a, rows, dt)
        state.t = self.t = self.t + dt
        return state

    def moved(self, variant: object, dt: float, goal: FloatArray) -> None:
        """None: a moved goal takes the variant's ``_step`` (:class:`RegularStep`)."""
        return None


#: An entry of :class:`AddressedPooledStep`: :data:`_Entry` and the address of its rows.
_AddressedEntry = tuple[State, FloatArray, FloatArray, FloatArray, FloatArray, int]


class AddressedPooledStep(PooledStep):
    """A :class:`PooledStep` whose compiled step takes addresses, not arrays.

    The call is ``s = native.call(a, address, dt)``: ``a`` is the address of
    :attr:`vector`, the execution's packed vector, and ``address`` that of the pooled
    state's ``rows`` (3, n), which the pool keeps with each entry.  The compiled wrapper
    converts an integer argument for about 340 instructions less than an array
    (docs/performance.md §4).  Each address is held with its array, so that it cannot
    outlive it: the pool holds the rows of its entries and :attr:`vector`, a new vector
    is given by :meth:`hold` (which takes its address), and a copy or an unpickled pool
    takes the addresses of its own arrays (never assign :attr:`a` of this pool: a vector
    is given with :meth:`hold`).  A state whose rows the call writes is one nobody else
    refers to (the rule of :class:`StatePool`).

    Parameters
    ----------
    n, native, t, limit
        As :class:`PooledStep`'s.
    vector : numpy.ndarray
        The execution's packed C-contiguous float64 vector.
    address_of : callable
        ``address_of(rows)``: the address of the data of a C-contiguous ``(3, n)``
        float64 array, as an ``int`` (called once per entry made).
    vector_address : callable
        ``vector_address(vector)``: the address of :attr:`vector`'s data (checked there).

    Attributes
    ----------
    vector : numpy.ndarray
        The vector whose address the compiled step takes (set by :meth:`hold`).
    """

    __slots__ = ("_address_of", "_vector_address", "vector")

    def __init__(
        self,
        n: int,
        native: Any,
        vector: FloatArray,
        address_of: Callable[[FloatArray], int],
        vector_address: Callable[[FloatArray], int],
        t: float = 0.0,
        limit: float = 0.0,
    ) -> None:
        super().__init__(n, native, vector_address(vector), t, limit)
        self._address_of, self._vector_address = address_of, vector_address
        self.vector = vector
        # the base's slots hold the longer entries of this pool (Any: mypy sees _Entry there)
        older: Any = self._new_entry()
        newer: Any = self._new_entry()
        self._older, self._newer = older, newer
        self.rows = newer[1]

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:  # type: ignore[override]
        """A copy steps the copied vector (copied or unpickled with its owner's, one object)."""
        return (
            AddressedPooledStep,
            (
                self._n,
                self.native,
                self.vector,
                self._address_of,
                self._vector_address,
                self.t,
                self.limit,
            ),
        )

    def hold(self, vector: FloatArray) -> None:
        """Step the execution of ``vector`` from now on (a re-packed vector; its address)."""
        self.a = self._vector_address(vector)
        self.vector = vector

    def _new_entry(self) -> _AddressedEntry:
        state, rows, y, dy, ddy = _entry(self._n)
        return state, rows, y, dy, ddy, self._address_of(rows)

    def take(self, t: float, s: float) -> State:
        """Not available: this pool's states are written by its compiled step alone.

        Raises
        ------
        NotImplementedError
            Always (its entries carry the rows' addresses; use :meth:`step`).
        """
        raise NotImplementedError(
            "AddressedPooledStep: its states are written by its compiled step (step()), "
            "not taken and written by the caller"
        )

    def step(self, variant: object, dt: float) -> State:
        """The state ``dt`` after the last one, as :meth:`PooledStep.step` (the same rule)."""
        entry: Any = self._older
        self._older = self._newer
        state, rows, y, dy, ddy, at = entry  # the same five references as _counts' locals
        if (_refcount(state), _refcount(rows), _refcount(y), _refcount(dy), _refcount(ddy)) != (
            self._unshared
        ):
            entry = self._new_entry()
            state, at = entry[0], entry[5]
        self._newer = entry
        call = self._call  # an attribute, not a method: load it, then call it
        state.s = call(self.a, at, dt)
        state.t = self.t = self.t + dt
        return state
