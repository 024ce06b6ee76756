"""DMP-rot (Koutras & Doulgeri 2020): the classical DMP with a rotation-based spatial scaling.

Identical to gmp_lib's classical DMP (docs/method.md §2: linear phase, linear gating,
25 Gaussians with ``a_h = 1``, ``K = 400``, ``D = 2 sqrt(K + 10)``, Euler,
fixed-duration rollout); only the spatial scaling changes (docs/method.md §3)::

    tau^2 y'' = K (g - y) - D tau y' + K_s W^T phi(s) u(s)
    K_s = (||g - y_0|| / ||g_d - y_d0||) R                  (raw demo endpoints)

with ``R`` the minimum-angle rotation taking the direction of
``g_d - y_d0`` to that of ``g - y_0`` (:class:`dmpbench.variants.core.scaling.RotationScaling`).
Because ``K_s (g_d - y_d0) = g - y_0``, the rollout is exactly
``y_0 + K_s (z - y_d0)`` with ``z`` the reproduction of the demo: a rotated,
uniformly scaled copy, never mirrored (``det R = +1``) and without the
per-axis overscaling of the classical scaling.
"""

from __future__ import annotations

from ..core.gating import Gating
from ..core.scaling import Scaling
from .dmp import ForcingTermDMP


class DMPRot(ForcingTermDMP):
    """DMP-rot: classical DMP with ``K_s = ratio · R`` (rot-min).

    Parameters
    ----------
    n_kernels : int
        Number of Gaussian kernels (25).
    stiffness : float
        ``K`` (400).
    damping : float, optional
        ``D``; default ``2 sqrt(K + 10)``.
    kernel_width : float
        Gaussian std scaling ``a_h`` (1.0).
    gating : str or Gating
        ``u(s)`` (``"linear"``, ``u(1) = 0.005``).
    scaling : str or Scaling
        Spatial scaling (``"rot"``).
    """

    name = "dmp_rot"
    label = "DMP-rot"

    def __init__(
        self,
        n_kernels: int = 25,
        stiffness: float = 400.0,
        damping: float | None = None,
        kernel_width: float = 1.0,
        gating: str | Gating = "linear",
        scaling: str | Scaling = "rot",
    ) -> None:
        super().__init__(
            n_kernels=n_kernels,
            stiffness=stiffness,
            damping=damping,
            kernel_width=kernel_width,
            gating=gating,
            scaling=scaling,
            formulation="classical",
        )
