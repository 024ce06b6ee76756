"""The one compiler of the per-step work: numba's ``njit`` with the on-disk cache.

Every compiled building block of the variants (kernels, phase, recursive least
squares, the control cycles) is decorated with :func:`jit`, and nothing else
compiles.  The options are chosen for reproducible numerics and for cheap
starts (docs/performance.md):

* ``cache=True``: the machine code is written next to the module
  (``__pycache__/*.nbi, *.nbc``) on the first call and loaded from there by
  later processes, parallel sweep workers included;
* ``fastmath=False``: no sum is reassociated and no multiply-add fused, so a
  compiled function gives the same bits on every CPU (the loops that must be fast
  are written as row updates, which vectorise without reassociation);
* ``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as numpy
  does, instead of raising (the callers validate their inputs first);
* ``nogil=True``: a compiled cycle releases the GIL (threaded sweeps).

Functions are compiled lazily, at their first call; every variant makes that
first call in ``fit``/``start``, so no measured step compiles.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])

#: The options every compiled function of the package shares.
JIT_OPTIONS: dict[str, Any] = {
    "cache": True,
    "fastmath": False,
    "error_model": "numpy",
    "nogil": True,
}


#: Every function compiled by :func:`jit`, in definition order (for the tests that check
#: that no step compiles: their ``signatures`` do not grow after ``start``).
COMPILED: list[Any] = []


def jit(func: F) -> F:
    """Compile ``func`` with :data:`JIT_OPTIONS` (nopython mode)."""
    compiled: F = numba.njit(**JIT_OPTIONS)(func)
    COMPILED.append(compiled)
    return compiled
