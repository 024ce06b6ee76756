"""Spatial scaling strategies ``K_s`` (paper eqs. (2), (4); spec §2-§4).

A scaling maps the demo's start-to-goal vector ``x_d = g_d - y_d0`` to the new
one ``x = g - y_0``; variants multiply their forcing term (classical family)
or their reference (DMP++, paper Sec. 4.2) by the matrix.  Each strategy is a
small object with one method, :meth:`Scaling.matrix`, so the variants that
differ only in the scaling share one implementation.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from variants.base import FloatArray


class Scaling:
    """Base class: ``K_s = matrix(x_demo, x_new)``."""

    name: ClassVar[str] = ""

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        """Return ``K_s`` (n, n) for demo vector ``x_demo`` and new vector ``x_new``."""
        raise NotImplementedError


class NoScaling(Scaling):
    """``K_s = I`` (DMP++, paper eq. (10))."""

    name = "none"

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        return np.eye(x_demo.shape[0])


class DiagonalScaling(Scaling):
    """Classical scaling ``K_s = diag((g - y_0) ./ (g_d - y_d0))`` (eq. (4); Ijspeert 2013).

    Raises
    ------
    ValueError
        If a DoF of the demo starts and ends at the same position: the
        classical scaling is undefined there.
    """

    name = "classical"

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        zero = np.flatnonzero(x_demo == 0.0)
        if zero.size:
            raise ValueError(
                f"classical scaling is undefined: the demo starts and ends at the same "
                f"position in DoF {zero.tolist()} (g_d - y_d0 = 0)"
            )
        return np.diag(x_new / x_demo)


SCALINGS: dict[str, type[Scaling]] = {"none": NoScaling, "classical": DiagonalScaling}


def make_scaling(spec: str | Scaling) -> Scaling:
    """Return a :class:`Scaling` from its name or instance."""
    if isinstance(spec, Scaling):
        return spec
    try:
        return SCALINGS[spec]()
    except KeyError:
        raise ValueError(
            f"unknown scaling '{spec}'; available: {', '.join(sorted(SCALINGS))}"
        ) from None
