"""The gating ``u(s)`` of the classical family, compiled (docs/method.md §2, §4).

:class:`dmpbench.variants.core.gating.Gating` names a kind code and a parameter;
:func:`gate_value` evaluates them, for the Python classes and the compiled step alike.
"""

from __future__ import annotations

import math

from ..interface import FloatArray
from .entry_points import ARRAY1, FLOAT, INT, signature
from .jit import jit

#: Kind codes of :func:`gate_value`.
GATE_LINEAR, GATE_EXPONENTIAL = 0, 1


@jit
def gate_value(kind: int, param: float, s: float) -> float:
    """``u(s)`` of the gating ``kind`` (docs/method.md §2).

    ``GATE_LINEAR``: ``u = max(0, 1 - (1 - u_end) s)`` with ``param = u_end``;
    ``GATE_EXPONENTIAL``: ``u = exp(-alpha s)`` with ``param = alpha``.
    A NaN phase gives NaN (as numpy's ``maximum``).
    """
    if kind == GATE_EXPONENTIAL:
        return math.exp(-param * s)
    u = 1.0 - (1.0 - param) * s
    if u < 0.0:
        return 0.0
    return u


@jit(signatures=(signature(INT, FLOAT, ARRAY1, ARRAY1),))
def gate_table(kind: int, param: float, s: FloatArray, out: FloatArray) -> None:
    """:func:`gate_value` at every phase of ``s`` (M,) into ``out`` (M,)."""
    for m in range(s.shape[0]):
        out[m] = gate_value(kind, param, s[m])
