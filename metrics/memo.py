"""Work shared by the metrics of one cell, computed once per evaluation.

Most built-in metrics start from the same views of a cell: the de-duplicated run
and its executed derivatives, the execution and the demo on a normalized-time
grid, the demo's derivatives.  :func:`evaluating` opens a scope for one cell
(:func:`dmpbench.metrics.registry.evaluate` opens it around the cell's metrics);
inside it, a function decorated with :func:`memoized` computes its result once
per cell and arguments and returns that same result to every later caller.
Outside a scope, or for another cell, it simply computes.

The results are shared, so they are handed out read-only: the arrays a memoized
function creates (and the arrays in the fields of a dataclass it returns) get
``writeable = False``, and a metric that would modify one in place raises
instead of changing what the next metric sees.  Arrays that are views of the
cell's own data (``base`` set) keep their flags.  A call that raises is not
remembered (it raises again).  docs/performance.md §5.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Hashable, Iterator
from contextlib import contextmanager
from typing import Any, ParamSpec, TypeVar

import numpy as np

P = ParamSpec("P")
R = TypeVar("R")

#: The open scopes, innermost last: (cell, {(function, args): result}).
_SCOPES: list[tuple[object, dict[tuple[Hashable, ...], Any]]] = []


@contextmanager
def evaluating(cell: object) -> Iterator[None]:
    """Share the :func:`memoized` results about ``cell`` until the block ends.

    Examples
    --------
    >>> calls = []
    >>> @memoized
    ... def twice(cell, k):
    ...     calls.append(k)
    ...     return 2 * k
    >>> cell = object()
    >>> with evaluating(cell):
    ...     twice(cell, 3), twice(cell, 3)
    (6, 6)
    >>> calls
    [3]
    >>> twice(cell, 3), calls  # outside the scope: computed again
    (6, [3, 3])
    """
    _SCOPES.append((cell, {}))
    try:
        yield
    finally:
        _SCOPES.pop()


def _freeze(value: Any) -> None:
    """Make the arrays ``value`` holds read-only: itself, its items (a tuple) or its
    array fields (a dataclass).  A view is frozen too (its base is left as it is), so
    that no metric can write through it into what the next metric reads."""
    if isinstance(value, np.ndarray):
        value.flags.writeable = False
    elif isinstance(value, tuple):
        for item in value:
            if isinstance(item, np.ndarray):
                _freeze(item)
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            item = getattr(value, f.name)
            if isinstance(item, np.ndarray):
                _freeze(item)


def memoized(fn: Callable[P, R]) -> Callable[P, R]:
    """Decorate ``fn(cell, *args)`` (hashable ``args``) to compute once per :func:`evaluating`.

    Raises
    ------
    TypeError
        From the call, if an argument after ``cell`` is not hashable.
    """

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        if not _SCOPES or kwargs or not args or _SCOPES[-1][0] is not args[0]:
            return fn(*args, **kwargs)
        memo = _SCOPES[-1][1]
        key = (fn, *args[1:])
        if key in memo:
            return memo[key]  # type: ignore[no-any-return]
        value = fn(*args, **kwargs)
        _freeze(value)
        memo[key] = value
        return value

    return wrapper
