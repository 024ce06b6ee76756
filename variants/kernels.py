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

from .base import FloatArray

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
        self._rows = np.empty((3, self.n_kernels))

    def values(self, s: FloatArray | float) -> FloatArray:
        """``phi(s)``, shape (N,) for scalar ``s`` or (M, N) for an array."""
        return self.derivatives(s)[0] if self.truncate is not None else self._values(s)

    def _values(self, s: FloatArray | float) -> FloatArray:
        return self._all(np.clip(np.asarray(s, dtype=float), self.s_min, self.s_max), order=0)[0]

    def derivatives(self, s: FloatArray | float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(phi, phi', phi'')`` with respect to ``s`` (each (N,) or (M, N)).

        Outside the valid range ``phi`` is the first/last unit vector and the
        derivatives are zero (docs/method.md §1).
        """
        s_arr = np.asarray(s, dtype=float)
        below, above = s_arr < self.s_min, s_arr > self.s_max
        outside = below | above
        phi, d1, d2 = self._all(np.where(outside, 0.5, s_arr), order=2)
        if np.any(outside):
            ends = np.zeros_like(phi)
            ends[..., 0] = below
            ends[..., -1] = above
            phi = np.where(outside[..., None], ends, phi)
            d1 = np.where(outside[..., None], 0.0, d1)
            d2 = np.where(outside[..., None], 0.0, d2)
        return phi, d1, d2

    def stacked(self, s: float) -> FloatArray:
        """Rows ``(phi, phi', phi'')`` at one phase, shape (3, N): the per-step fast path.

        With ``a = psi``, ``b = (s - c) psi``, ``c2 = (s - c)^2 psi``:
        ``psi' = -2h b``, ``psi'' = -2h a + 4h^2 c2``, and the normalisation
        ``phi = psi/S``, ``phi' = (psi' - phi S')/S``,
        ``phi'' = (psi'' - 2 phi' S' - phi S'')/S`` is one 3x3 linear map of
        ``(a, b, c2)``, so the whole evaluation is a handful of vector operations.
        """
        s = float(s)
        if not (self.s_min <= s <= self.s_max):
            return np.vstack(self.derivatives(s))
        M = self._rows
        d = M[1]
        np.subtract(s, self.centers, out=d)
        np.multiply(d, d, out=M[2])
        np.multiply(M[2], -self.h, out=M[0])
        np.exp(M[0], out=M[0])
        if self.truncate is not None:
            M[0][M[0] < self.truncate] = 0.0
        M[1] *= M[0]
        M[2] *= M[0]
        sa, sb, sc = M.sum(axis=1).tolist()
        h = self.h
        S = sa + self.normalizer_eps
        dS = -2.0 * h * sb
        ddS = -2.0 * h * sa + 4.0 * h * h * sc
        iS = 1.0 / S
        # phi' = (-2h b)/S - (S'/S^2) a
        t10, t11 = -dS * iS * iS, -2.0 * h * iS
        # phi'' = (-2h a + 4h^2 c2 - 2 S' phi' - S'' phi)/S
        t20 = (-2.0 * h - 2.0 * dS * t10 - ddS * iS) * iS
        t21 = -2.0 * dS * t11 * iS
        t22 = 4.0 * h * h * iS
        T = np.array([[iS, 0.0, 0.0], [t10, t11, 0.0], [t20, t21, t22]])
        return T @ M

    def _all(self, s: FloatArray, order: int) -> tuple[FloatArray, ...]:
        # psi' = -2h (s - c) psi ;  psi'' = -2h (psi + (s - c) psi')
        d = s[..., None] - self.centers
        psi = np.exp(-self.h * d * d)
        if self.truncate is not None:
            psi = np.where(psi < self.truncate, 0.0, psi)
        S = psi.sum(axis=-1, keepdims=True) + self.normalizer_eps
        phi = psi / S
        if order == 0:
            return (phi,)
        dpsi = -2.0 * self.h * d * psi
        ddpsi = -2.0 * self.h * (psi + d * dpsi)
        dS = dpsi.sum(axis=-1, keepdims=True)
        ddS = ddpsi.sum(axis=-1, keepdims=True)
        dphi = (dpsi - phi * dS) / S
        ddphi = (ddpsi - 2.0 * dphi * dS - phi * ddS) / S
        return phi, dphi, ddphi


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

    def values(self, s: FloatArray | float) -> FloatArray:
        """``phi(s)``, shape (N,) for scalar ``s`` or (M, N) for an array of M phases."""
        s_arr = np.asarray(s, dtype=float)
        r = self.h * (s_arr[..., None] - self.centers)
        q = 1.0 - r * r
        inside = q > 0.0
        psi = np.zeros_like(q)
        psi[inside] = np.exp(-1.0 / q[inside])
        return psi / (psi.sum(axis=-1, keepdims=True) + self.normalizer_eps)
