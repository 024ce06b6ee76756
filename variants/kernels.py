"""Kernel bases on the phase: normalized Gaussians (spec §1) and their derivatives.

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

from variants.base import FloatArray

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
        If given, ``psi < truncate`` is set to 0 (the MPC basis of spec §7).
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
        # Valid range: where exp() of every kernel does not underflow (spec §1).
        reach = math.sqrt(-_LOG_REALMIN / self.h)
        if truncate is not None:
            reach = math.sqrt(-math.log(truncate) / self.h)
        self.s_min = float(self.centers[0] - reach)
        self.s_max = float(self.centers[-1] + reach)

    def values(self, s: FloatArray | float) -> FloatArray:
        """``phi(s)``, shape (N,) for scalar ``s`` or (M, N) for an array."""
        s_arr = np.asarray(s, dtype=float)
        phi = self._all(np.clip(s_arr, self.s_min, self.s_max), order=0)[0]
        return phi

    def derivatives(self, s: FloatArray | float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(phi, phi', phi'')`` with respect to ``s`` (each (N,) or (M, N)).

        Outside the valid range ``phi`` is the first/last unit vector and the
        derivatives are zero (spec §1).
        """
        s_arr = np.asarray(s, dtype=float)
        phi, d1, d2 = self._all(np.clip(s_arr, self.s_min, self.s_max), order=2)
        outside = (s_arr < self.s_min) | (s_arr > self.s_max)
        if np.any(outside):
            d1 = np.where(outside[..., None], 0.0, d1)
            d2 = np.where(outside[..., None], 0.0, d2)
        return phi, d1, d2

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
    return W
