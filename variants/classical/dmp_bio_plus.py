"""DMP-bio+ (Ginesi et al. 2021) as re-implemented in the authors' MATLAB code (docs/method.md §4).

Bio-inspired transformation system (Hoffmann et al. 2009)::

    tau^2 y'' = K (g - y) - D tau y' - K (g - y_0) u(s) + K M W^T phi(s) u(s)

trained on ``F_d = (tau^2 y_d'' + D tau y_d' - K (g_d - y_d) + K (g_d - y_d0) u) / (K u)``
by least squares, with

* mollifier kernels (finite support, :class:`dmpbench.variants.core.kernels.MollifierBasis`);
* linear gating ``u(s) = max(0, 1 - 0.995 s)``;
* the roto-dilatation ``M = (||x||/||x_d||) A(x)^T A(x_d)``
  (:class:`dmpbench.variants.core.scaling.RotoDilatation`);
* ``K = 400``, ``D = 2 sqrt(K + 10)``, linear phase ``s = t/T``, Euler and
  the fixed-duration rollout of the classical family.

The plain bio-inspired DMP (``DMP_bio`` of [M]: Gaussian kernels with
``a_h = 1`` and exponential gating ``exp(-alpha s)``, ``alpha = -ln 0.005``) is
the same class with ``kernels="gaussian", gating="exponential"``.

Note: since ``M (g_d - y_d0) = g - y_0``, the gating term also transforms
with ``M`` (``-K (g - y_0) u = M · (-K (g_d - y_d0) u)``), so the rollout is
exactly ``y_0 + M (z - y_d0)`` with ``z`` the demo reproduction.
"""

from __future__ import annotations

from ..core.gating import Gating
from ..core.kernels import Basis, GaussianBasis, MollifierBasis
from ..core.scaling import Scaling
from .dmp import ForcingTermDMP

_KERNELS = ("mollifier", "gaussian")


class DMPBioPlus(ForcingTermDMP):
    """DMP-bio+: bio-inspired DMP with mollifier kernels and roto-dilatation.

    Parameters
    ----------
    n_kernels : int
        Number of kernels (25).
    stiffness : float
        ``K`` (400).
    damping : float, optional
        ``D``; default ``2 sqrt(K + 10)``.
    kernels : {"mollifier", "gaussian"}
        Kernel basis: finite-support mollifiers (bio+) or gmp_lib Gaussians
        (plain bio-inspired DMP).
    kernel_width : float
        Gaussian std scaling ``a_h`` (only for ``kernels="gaussian"``; 1.0).
    gating : str or Gating
        ``u(s)``: ``"linear"`` (bio+, ``1 - 0.995 s``) or ``"exponential"``
        (plain bio).
    scaling : str or Scaling
        Spatial scaling of the forcing term (``"rotodilation"``).
    """

    name = "dmp_bio_plus"
    label = "DMP-bio+"

    def __init__(
        self,
        n_kernels: int = 25,
        stiffness: float = 400.0,
        damping: float | None = None,
        kernels: str = "mollifier",
        kernel_width: float = 1.0,
        gating: str | Gating = "linear",
        scaling: str | Scaling = "rotodilation",
    ) -> None:
        if kernels not in _KERNELS:
            raise ValueError(f"kernels must be one of {_KERNELS}, got {kernels!r}")
        self.kernels = kernels
        super().__init__(
            n_kernels=n_kernels,
            stiffness=stiffness,
            damping=damping,
            kernel_width=kernel_width,
            gating=gating,
            scaling=scaling,
            formulation="bio",
        )

    def _make_basis(self) -> Basis:
        """Mollifier kernels (bio+) or gmp_lib's normalized Gaussians (plain bio)."""
        if self.kernels == "mollifier":
            return MollifierBasis(self.n_kernels)
        return GaussianBasis(self.n_kernels, self.kernel_width, normalizer_eps=1e-16)
