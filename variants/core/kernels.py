"""Kernel bases on the phase: normalized Gaussians (docs/method.md §1) and their derivatives.

Every basis maps a phase ``s`` to a vector ``phi(s)`` of ``N`` regressor values
that form a partition of unity.  :class:`GaussianBasis` also gives the analytic
phase derivatives ``phi'`` and ``phi''`` used by DMP++, VMP and the
kinematic-limits MPC; time derivatives follow from the chain rule
``dphi/dt = phi' sdot`` and ``d2phi/dt2 = phi'' sdot^2 + phi' sddot``.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from ..compiled.basis import gaussian_rows, gaussian_table, mollifier_table
from ..interface import FloatArray

_LOG_REALMIN = math.log(np.finfo(float).tiny)


class Basis(Protocol):
    """What a variant needs from a kernel basis."""

    n_kernels: int

    def values(self, s: FloatArray | float) -> FloatArray:
        """``phi(s)``: shape (N,) for a scalar, (M, N) for M phases."""
        ...


class GaussianBasis:
    r"""Normalized Gaussian kernels with equally spaced centres on [0, 1].

    ``c_i = (i-1)/(N-1)``, ``h = 1/(a_h \Delta c)^2``,
    ``psi_i(s) = exp(-h (s - c_i)^2)`` and ``phi_i = psi_i / (sum_k psi_k + eps)``.

    Parameters
    ----------
    n_kernels : int
        Number of kernels ``N`` (>= 2).
    width : float
        Kernel std scaling ``a_h`` (1.5 for the GMP of DMP++/VMP, 1.0 for the
        gmp_lib classical DMP).
    normalizer_eps : float
        ``eps`` added to the normaliser (0 for the GMP, 1e-16 for gmp_lib).
    truncate : float, optional
        If given, ``psi < truncate`` is set to 0 (the MPC basis of docs/method.md §7).
    """

    def __init__(
        self,
        n_kernels: int,
        width: float = 1.5,
        normalizer_eps: float = 0.0,
        truncate: float | None = None,
    ) -> None:
        if int(n_kernels) != n_kernels or n_kernels < 2:
            raise ValueError(f"n_kernels must be an integer >= 2, got {n_kernels!r}")
        if not width > 0:
            raise ValueError(f"kernel width must be > 0, got {width!r}")
        self.n_kernels = int(n_kernels)
        self.width = float(width)
        self.normalizer_eps = float(normalizer_eps)
        self.truncate = truncate
        self.centers = np.linspace(0.0, 1.0, self.n_kernels)
        dc = 1.0 / (self.n_kernels - 1)
        self.h = 1.0 / (self.width * dc) ** 2
        # Valid range: where exp() of every kernel does not underflow (docs/method.md §1).
        reach = math.sqrt(-_LOG_REALMIN / self.h)
        if truncate is not None:
            reach = math.sqrt(-math.log(truncate) / self.h)
        self.s_min = float(self.centers[0] - reach)
        self.s_max = float(self.centers[-1] + reach)
        self._truncate = 0.0 if truncate is None else float(truncate)  # psi < 0 never holds

    @property
    def params(self) -> tuple[FloatArray, float, float, float]:
        """``(centers, h, eps, truncate)``: the arguments of the compiled kernel functions."""
        return self.centers, self.h, self.normalizer_eps, self._truncate

    def values(self, s: FloatArray | float) -> FloatArray:
        """``phi(s)``, shape (N,) for scalar ``s`` or (M, N) for an array.

        Without truncation ``s`` is first clipped to the valid range; with it,
        ``phi`` is the first/last unit vector outside (as :meth:`derivatives`).
        """
        if self.truncate is not None:
            return self.derivatives(s)[0]
        return self._table(np.clip(np.asarray(s, dtype=float), self.s_min, self.s_max), 0)[0]

    def derivatives(self, s: FloatArray | float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(phi, phi', phi'')`` with respect to ``s`` (each (N,) or (M, N)).

        Outside the valid range ``phi`` is the first/last unit vector and the
        derivatives are zero (docs/method.md §1).
        """
        phi, d1, d2 = self._table(np.asarray(s, dtype=float), 2)
        return phi, d1, d2

    def stacked(self, s: float) -> FloatArray:
        """Rows ``(phi, phi', phi'')`` at one phase, shape (3, N): the per-step evaluation."""
        out = np.empty((3, self.n_kernels))
        gaussian_rows(float(s), *self.params, self.s_min, self.s_max, 2, out)
        return out

    def _table(self, s: FloatArray, order: int) -> FloatArray:
        """Rows up to ``order`` at every phase of ``s``: shape (3, *s.shape, N)."""
        flat = np.ascontiguousarray(s, dtype=float).reshape(-1)
        out = np.zeros((3, flat.size, self.n_kernels))
        gaussian_table(flat, *self.params, self.s_min, self.s_max, order, out)
        return out.reshape((3, *s.shape, self.n_kernels))


def time_derivatives(
    dphi: FloatArray, ddphi: FloatArray, sdot: float, sddot: float
) -> tuple[FloatArray, FloatArray]:
    """Chain rule: ``(phi' sdot, phi'' sdot^2 + phi' sddot)``."""
    return dphi * sdot, ddphi * (sdot * sdot) + dphi * sddot


def least_squares_weights(phi: FloatArray, targets: FloatArray) -> FloatArray:
    """Ordinary least squares ``argmin_W sum_j ||targets_j - W^T phi_j||^2``.

    Parameters
    ----------
    phi : numpy.ndarray, shape (m, N)
        Regressor rows.
    targets : numpy.ndarray, shape (m, n)
        Values to fit.

    Returns
    -------
    numpy.ndarray, shape (N, n)
        The weights ``W``.
    """
    W, *_ = np.linalg.lstsq(phi, targets, rcond=None)
    return np.asarray(W, dtype=float)  # float64 already; typed as such (no copy)


class MollifierBasis:
    r"""Normalized mollifier (finite-support bump) kernels of DMP-bio+ (Ginesi et al. 2021).

    See docs/method.md §4.

    Centres ``c_i = (i-1)/(N-1)`` on [0, 1] (uniform, as in the MATLAB
    re-implementation), ``h = 1/\Delta c`` and::

        r_i(s)   = |h (s - c_i)|
        psi_i(s) = exp(-1 / (1 - r_i^2))   if r_i < 1,   else 0
        phi_i(s) = psi_i(s) / (sum_k psi_k(s) + 1e-16)

    The support radius equals the centre spacing, so at most two kernels are
    active at any ``s`` and exactly one at a centre; each ``psi_i`` is
    infinitely differentiable, so the ``phi_i`` are smooth on [0, 1] where they
    form a partition of unity.  Outside ``(-\Delta c, 1 + \Delta c)`` every
    ``phi_i`` is exactly zero.

    Parameters
    ----------
    n_kernels : int
        Number of kernels ``N`` (>= 2).
    """

    def __init__(self, n_kernels: int) -> None:
        if int(n_kernels) != n_kernels or n_kernels < 2:
            raise ValueError(f"n_kernels must be an integer >= 2, got {n_kernels!r}")
        self.n_kernels = int(n_kernels)
        self.centers = np.linspace(0.0, 1.0, self.n_kernels)
        self.h = float(self.n_kernels - 1)  # 1 / Δc
        self.normalizer_eps = 1e-16

    @property
    def params(self) -> tuple[FloatArray, float, float]:
        """``(centers, h, eps)``: the arguments of :func:`mollifier_values`."""
        return self.centers, self.h, self.normalizer_eps

    def values(self, s: FloatArray | float) -> FloatArray:
        """``phi(s)``, shape (N,) for scalar ``s`` or (M, N) for an array of M phases."""
        s_arr = np.asarray(s, dtype=float)
        flat = np.ascontiguousarray(s_arr).reshape(-1)
        out = np.empty((flat.size, self.n_kernels))
        mollifier_table(flat, *self.params, out)
        return out.reshape((*s_arr.shape, self.n_kernels))
