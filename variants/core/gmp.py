"""The GMP regressor: a weighted sum of normalized Gaussians fitted to a demo (docs/method.md §1).

``f_p(s) = W^T phi(s)`` trained by ordinary least squares on the demo's
normalized phases.  Shared by DMP++, VMP and the kinematic-limits MPC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..interface import Demo, FloatArray
from .kernels import GaussianBasis, least_squares_weights, time_derivatives


@dataclass
class GMP:
    """A trained ``f_p(s) = W^T phi(s)``.

    Attributes
    ----------
    basis : GaussianBasis
        The kernels.
    W : numpy.ndarray, shape (N, n)
        Trained weights ``W_0``.
    """

    basis: GaussianBasis
    W: FloatArray

    @classmethod
    def fit(cls, demo: Demo, n_kernels: int = 25, width: float = 1.5) -> GMP:
        """Least-squares fit on ``(s_j, y_d,j)`` with ``s_j = (t_j - t_1)/T_d``."""
        basis = GaussianBasis(n_kernels, width)
        W = least_squares_weights(basis.values(demo.phase), demo.y)
        return cls(basis, W)

    @property
    def y0(self) -> FloatArray:
        """Learned start ``W^T phi(0)``."""
        return self.W.T @ self.basis.values(0.0)

    @property
    def goal(self) -> FloatArray:
        """Learned goal ``W^T phi(1)``."""
        return self.W.T @ self.basis.values(1.0)

    def position(self, s: FloatArray | float) -> FloatArray:
        """``f_p(s)``: (n,) for scalar ``s``, (M, n) for an array."""
        return self.basis.values(s) @ self.W

    def evaluate(
        self, s: FloatArray | float, sdot: float, sddot: float = 0.0
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity and acceleration of ``f_p`` in time at ``(s, sdot, sddot)``."""
        phi, d1, d2 = self.basis.derivatives(s)
        dphi, ddphi = time_derivatives(d1, d2, sdot, sddot)
        return phi @ self.W, dphi @ self.W, ddphi @ self.W


def acceleration_prior(basis: GaussianBasis, metric: str, grid: int, reg: float) -> FloatArray:
    """Prior ``P_0`` of DMP++ (docs/method.md §5.6, paper Remark 5).

    ``P_0 = (sum_{s in grid} phi^(k)(s) phi^(k)(s)^T + reg I)^-1`` on ``grid``
    equally spaced phases in [0, 1], with ``k = 2`` for the ``"acceleration"``
    metric (eq. (11a)), ``k = 1`` for ``"velocity"`` and ``k = 0`` for
    ``"position"`` (Remark 5).  The ``reg I`` term makes the paper's singular
    sum invertible ([M] uses 101 points and reg = 0.1).
    """
    s = np.linspace(0.0, 1.0, grid)
    phi, d1, d2 = basis.derivatives(s)
    try:
        F = {"acceleration": d2, "velocity": d1, "position": phi}[metric]
    except KeyError:
        raise ValueError(
            f"unknown DMP++ metric '{metric}' (use 'acceleration', 'velocity' or 'position')"
        ) from None
    A = F.T @ F + reg * np.eye(basis.n_kernels)
    P0 = np.linalg.inv(A)
    return 0.5 * (P0 + P0.T)
