"""Gating functions ``u(s)`` that fade the forcing term of the classical family.

See docs/method.md §2 and §4.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from .base import FloatArray


class Gating:
    """Base class: ``u(s)`` with ``u(0) = 1`` decreasing towards 0."""

    name: ClassVar[str] = ""

    def __call__(self, s: FloatArray | float) -> FloatArray:
        raise NotImplementedError


class LinearGating(Gating):
    """``u(s) = max(0, 1 - (1 - u_end) s)`` (gmp_lib; ``u(1) = u_end``)."""

    name = "linear"

    def __init__(self, u_end: float = 0.005) -> None:
        if not 0.0 < u_end < 1.0:
            raise ValueError(f"u_end must be in (0, 1), got {u_end!r}")
        self.u_end = float(u_end)

    def __call__(self, s: FloatArray | float) -> FloatArray:
        return np.maximum(0.0, 1.0 - (1.0 - self.u_end) * np.asarray(s, dtype=float))


class ExponentialGating(Gating):
    """``u(s) = exp(-alpha s)`` with ``alpha = -ln(u_end)`` (Ijspeert's decaying phase)."""

    name = "exponential"

    def __init__(self, u_end: float = 0.005) -> None:
        if not 0.0 < u_end < 1.0:
            raise ValueError(f"u_end must be in (0, 1), got {u_end!r}")
        self.alpha = -math.log(u_end)

    def __call__(self, s: FloatArray | float) -> FloatArray:
        return np.exp(-self.alpha * np.asarray(s, dtype=float))


GATINGS: dict[str, type[Gating]] = {"linear": LinearGating, "exponential": ExponentialGating}


def make_gating(spec: str | Gating) -> Gating:
    """Return a :class:`Gating` from its name or instance."""
    if isinstance(spec, Gating):
        return spec
    try:
        return GATINGS[spec]()
    except KeyError:
        raise ValueError(
            f"unknown gating '{spec}'; available: {', '.join(sorted(GATINGS))}"
        ) from None
