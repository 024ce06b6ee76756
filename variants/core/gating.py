"""Gating functions ``u(s)`` that fade the forcing term of the classical family.

See docs/method.md §2 and §4.  Each strategy is a kind code and one parameter
(:attr:`Gating.kind`, :attr:`Gating.param`) evaluated by the compiled
:func:`gate_value`, which both :meth:`Gating.__call__` and the compiled step of
the classical family (:mod:`dmpbench.variants.compiled.forcing_step`) call.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..compiled.gating import GATE_EXPONENTIAL, GATE_LINEAR, gate_table
from ..interface import FloatArray


class Gating:
    """Base class: ``u(s)`` with ``u(0) = 1`` decreasing towards 0.

    A subclass sets :attr:`kind` (a kind code of :func:`gate_value`) and
    :attr:`param`; the evaluation is the compiled :func:`gate_value`.
    """

    name: ClassVar[str] = ""
    #: Kind code of :func:`gate_value` (``GATE_LINEAR``, ``GATE_EXPONENTIAL``).
    kind: ClassVar[int] = -1

    @property
    def param(self) -> float:
        """The parameter :func:`gate_value` takes for this kind."""
        raise NotImplementedError

    def __call__(self, s: FloatArray | float) -> FloatArray:
        """``u(s)``: a scalar for a scalar ``s``, an array of the shape of ``s`` otherwise."""
        s_arr = np.asarray(s, dtype=float)
        flat = np.ascontiguousarray(s_arr).reshape(-1)
        out = np.empty(flat.size)
        gate_table(self.kind, self.param, flat, out)
        result: FloatArray = out.reshape(s_arr.shape)[()]
        return result


class LinearGating(Gating):
    """``u(s) = max(0, 1 - (1 - u_end) s)`` (gmp_lib; ``u(1) = u_end``).

    Parameters
    ----------
    u_end : float
        ``u(1)``, in (0, 1).
    """

    name = "linear"
    kind = GATE_LINEAR

    def __init__(self, u_end: float = 0.005) -> None:
        if not 0.0 < u_end < 1.0:
            raise ValueError(f"u_end must be in (0, 1), got {u_end!r}")
        self.u_end = float(u_end)

    @property
    def param(self) -> float:
        """``u_end``."""
        return self.u_end


class ExponentialGating(Gating):
    """``u(s) = exp(-alpha s)`` with ``alpha = -ln(u_end)`` (Ijspeert's decaying phase).

    Parameters
    ----------
    u_end : float
        ``u(1)``, in (0, 1).
    """

    name = "exponential"
    kind = GATE_EXPONENTIAL

    def __init__(self, u_end: float = 0.005) -> None:
        if not 0.0 < u_end < 1.0:
            raise ValueError(f"u_end must be in (0, 1), got {u_end!r}")
        self.alpha = -math.log(u_end)

    @property
    def param(self) -> float:
        """``alpha``."""
        return self.alpha


GATINGS: dict[str, type[Gating]] = {"linear": LinearGating, "exponential": ExponentialGating}


def make_gating(spec: str | Gating) -> Gating:
    """Return a :class:`Gating` from its name or instance.

    Raises
    ------
    ValueError
        For an unknown name.
    TypeError
        For a :class:`Gating` instance without a compiled kind (a subclass
        must set :attr:`Gating.kind` to a code of :func:`gate_value`).
    """
    if isinstance(spec, Gating):
        if type(spec).__call__ is not Gating.__call__:  # the step would not call it
            raise TypeError(
                f"gating {type(spec).__name__} overrides __call__: the compiled step evaluates "
                "u(s) from Gating.kind and Gating.param only, so its fit and steps would differ"
            )
        if spec.kind not in (GATE_LINEAR, GATE_EXPONENTIAL):
            raise TypeError(
                f"gating {type(spec).__name__} has no compiled kind (Gating.kind must be "
                "GATE_LINEAR or GATE_EXPONENTIAL, with Gating.param its parameter)"
            )
        return spec
    try:
        return GATINGS[spec]()
    except KeyError:
        raise ValueError(
            f"unknown gating '{spec}'; available: {', '.join(sorted(GATINGS))}"
        ) from None
