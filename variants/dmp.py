"""Classical DMP (Ijspeert et al. 2013) as the gmp_lib version used for the paper's figures.

The classical family (classical, DMP-rot, DMP-bio+) shares one implementation,
:class:`ForcingTermDMP`, and differs only in small strategy objects: the kernel
basis, the gating ``u(s)``, the spatial scaling ``K_s`` and the formulation.

Classical formulation (docs/method.md §2)::

    tau^2 y'' = K (g - y) - D tau y' + K_s W^T phi(s) u(s)
    K_s = diag((g - y0) ./ (g_d - y_d0))                   (raw demo endpoints)

trained on ``F_d(s_j) = (tau^2 y_d'' + D tau y_d' - K (g_d - y_d)) / u(s_j)``
by least squares.  Bio-inspired formulation (Hoffmann 2009, docs/method.md §4)::

    tau^2 y'' = K (g - y) - D tau y' - K (g - y0) u(s) + K M W^T phi(s) u(s)

trained on ``F_d = (tau^2 y_d'' + D tau y_d' - K (g_d - y_d) + K (g_d - y_d0) u) / (K u)``.

Phase ``s = t / tau`` with ``tau = T`` (the commanded duration: temporal
scaling), explicit Euler with the old values, ``y(0) = y0``, ``y'(0) = 0`` (a step
longer than the stable Euler step of the spring-damper, :func:`euler_step_bound`,
is integrated in equal sub-steps within it),
and a fixed-length rollout that stops at ``T`` (no convergence tail).
"""

from __future__ import annotations

import numpy as np

from .base import FIXED_DURATION, Changes, Demo, FloatArray, State, Variant
from .gating import Gating, make_gating
from .kernels import Basis, GaussianBasis, least_squares_weights
from .scaling import Scaling, make_scaling
from .validation import euler_step_bound, euler_substeps, spring_damper


class ForcingTermDMP(Variant):
    """A DMP with a gated forcing term, parametrised by strategies.

    Parameters
    ----------
    n_kernels : int
        Number of kernels (25).
    stiffness : float
        ``K`` (400, gmp_lib).
    damping : float, optional
        ``D``; default ``2 sqrt(K + 10)``.
    kernel_width : float
        Gaussian std scaling ``a_h`` (1.0, gmp_lib).
    gating : str or Gating
        ``u(s)``; ``"linear"`` (gmp_lib) or ``"exponential"``.
    scaling : str or Scaling
        Spatial scaling ``K_s``.
    formulation : {"classical", "bio"}
        Transformation system (see module docstring).

    Attributes
    ----------
    K, D : float
        The gains in force.
    gate : Gating
        The gating strategy built from ``gating``.
    spatial_scaling : Scaling
        The scaling strategy built from ``scaling``.
    """

    name = "dmp"
    label = "DMP"
    capabilities = frozenset({"online_goal"})
    stopping = FIXED_DURATION

    def __init__(
        self,
        n_kernels: int = 25,
        stiffness: float = 400.0,
        damping: float | None = None,
        kernel_width: float = 1.0,
        gating: str | Gating = "linear",
        scaling: str | Scaling = "classical",
        formulation: str = "classical",
    ) -> None:
        super().__init__()
        if formulation not in ("classical", "bio"):
            raise ValueError(f"formulation must be 'classical' or 'bio', got {formulation!r}")
        self.K, self.D = spring_damper(stiffness, damping)
        self.n_kernels = int(n_kernels)
        self.stiffness, self.damping = stiffness, damping
        self.kernel_width = float(kernel_width)
        self.gating, self.scaling, self.formulation = gating, scaling, formulation
        self.gate = make_gating(gating)
        self.spatial_scaling = make_scaling(scaling)
        self.basis = self._make_basis()

    def _make_basis(self) -> Basis:
        """The kernel basis strategy (Gaussians with gmp_lib's normaliser)."""
        return GaussianBasis(self.n_kernels, self.kernel_width, normalizer_eps=1e-16)

    # ------------------------------------------------------------------ fit
    def _fit(self, demo: Demo) -> None:
        tau = demo.duration
        s = demo.phase
        u = self.gate(s)[:, None]
        if np.any(u <= 0):
            raise ValueError("gating vanishes on the demo phases; cannot divide the forcing target")
        yd0, gd = demo.y[0], demo.y[-1]
        F = tau * tau * demo.ddy + self.D * tau * demo.dy - self.K * (gd - demo.y)
        if self.formulation == "bio":
            F = (F + self.K * (gd - yd0) * u) / (self.K * u)
        else:
            F = F / u
        self.W_ = least_squares_weights(self.basis.values(s), F)
        self.yd0_, self.gd_ = yd0.copy(), gd.copy()

    # ---------------------------------------------------------------- start
    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._tau = duration
        self._h_max = euler_step_bound(self.K, self.D, duration)
        self._t = 0.0
        self._y = y0.copy()
        self._dy = np.zeros_like(y0)
        self._set_goal(goal)
        self._cache_forcing()
        return State(0.0, 0.0, y0.copy(), self._dy.copy(), self._acceleration())

    def _set_goal(self, goal: FloatArray) -> None:
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        self._g = goal
        self.Ks_ = self.spatial_scaling.matrix(self.gd_ - self.yd0_, goal - self._y0)
        self._KsT = self.Ks_.T.copy()

    def _cache_forcing(self) -> None:
        s = self._t / self._tau
        u = float(self.gate(s))
        self._s = s
        self._f = (self.basis.values(s) @ self.W_) * u  # forcing in demo space, gated
        self._u = u

    def _acceleration(self) -> FloatArray:
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        tau = self._tau
        acc = self.K * (self._g - self._y) - self.D * tau * self._dy
        if self.formulation == "bio":
            acc += self.K * (self._f @ self._KsT) - self.K * (self._g - self._y0) * self._u
        else:
            acc += self._f @ self._KsT
        return acc / (tau * tau)

    # ----------------------------------------------------------------- step
    def _step(self, dt: float, changes: Changes) -> State:
        if changes.goal is not None:
            self._set_goal(changes.goal)
        n = euler_substeps(dt, self._h_max)
        if n == 1:
            ddy = self._acceleration()
            self._y = self._y + dt * self._dy
            self._dy = self._dy + dt * ddy
            self._t += dt
            self._cache_forcing()
        else:  # dt beyond the stable Euler step: equal sub-steps (docs/method.md §2)
            t_end, h = self._t + dt, dt / n
            for _ in range(n):
                ddy = self._acceleration()
                self._y = self._y + h * self._dy
                self._dy = self._dy + h * ddy
                self._t += h
                self._cache_forcing()
            self._t = t_end
            self._cache_forcing()
        return State(self._t, self._s, self._y.copy(), self._dy.copy(), self._acceleration())


class ClassicalDMP(ForcingTermDMP):
    """Classical DMP (Ijspeert et al. 2013): diagonal scaling, Gaussian kernels, linear gating."""

    name = "dmp"
    label = "DMP"
