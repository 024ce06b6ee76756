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

Phase stopping (Ijspeert et al. 2013; docs/method.md §2.1): with
``phase_stopping = a_e > 0`` the variant declares ``measured_state`` and a step
given the measured position ``y_m`` runs on a clock slowed by
``1 + a_e ||y_m - y||^2``, the phase and the transformation system alike, so
the command waits for a robot that is held back.  A step is
one call of the compiled :func:`dmpbench.variants.compiled.forcing_step.forcing_step`.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled.entry_points import NativeCall
from ..compiled.forcing_step import ROWS, basis_kind, forcing_step, pack_execution, state_rows
from ..core.dynamics import euler_step_bound, spring_damper, substep_limit
from ..core.gating import Gating, make_gating
from ..core.kernels import Basis, GaussianBasis, least_squares_weights
from ..core.scaling import Scaling, make_scaling
from ..interface import FIXED_DURATION, Changes, Demo, FloatArray, State, Variant, per_instance
from ..state_pool import PooledStep, hook_replaced

#: The compiled step, called past the dispatcher's type lookup once loaded (its arguments are
#: the execution's own arrays, :class:`~dmpbench.variants.compiled.entry_points.NativeCall`)
#: by the regular step, :class:`~dmpbench.variants.state_pool.PooledStep`.
_FORCING_STEP = NativeCall(forcing_step)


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
    phase_stopping : float
        Gain ``a_e`` [1/m^2] of phase stopping (docs/method.md §2.1); 0 (default)
        ignores a measured state, > 0 declares ``measured_state``.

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
    basis_parameter = "n_kernels"
    stopping = FIXED_DURATION

    @per_instance(frozenset({"online_goal"}))
    def capabilities(self) -> frozenset[str]:
        """The declared capabilities, with ``measured_state`` when ``phase_stopping > 0``."""
        declared: frozenset[str] = type(self).capabilities
        return declared | {"measured_state"} if self._gain > 0.0 else declared

    def __init__(
        self,
        n_kernels: int = 25,
        stiffness: float = 400.0,
        damping: float | None = None,
        kernel_width: float = 1.0,
        gating: str | Gating = "linear",
        scaling: str | Scaling = "classical",
        formulation: str = "classical",
        phase_stopping: float = 0.0,
    ) -> None:
        super().__init__()
        if formulation not in ("classical", "bio"):
            raise ValueError(f"formulation must be 'classical' or 'bio', got {formulation!r}")
        gain = float(phase_stopping)
        if not (math.isfinite(gain) and gain >= 0.0):
            raise ValueError(f"phase_stopping must be a finite gain >= 0, got {phase_stopping!r}")
        self.phase_stopping = phase_stopping
        self._gain = gain
        self.K, self.D = spring_damper(stiffness, damping)
        self.n_kernels = int(n_kernels)
        self.stiffness, self.damping = stiffness, damping
        self.kernel_width = float(kernel_width)
        self.gating, self.scaling, self.formulation = gating, scaling, formulation
        self.gate = make_gating(gating)
        self.spatial_scaling = make_scaling(scaling)
        self.basis = self._make_basis()
        basis_kind(self.basis)  # refuses a basis the compiled step cannot evaluate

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
        self._time: float | None = None  # the execution's time once phase stopping slowed it
        self._rate = 1.0  # phase-clock rate of the next step (phase stopping)
        bio = self.formulation == "bio"
        # the phase clock t (s = t / tau) is an entry of the packed vector e the compiled step
        # takes; its rows z (a view, :attr:`_z`) hold y, dy, the goal, K_s^T and W
        self._e = pack_execution(
            self.K, self.D, duration, self._h_max, bio, self.gate, self.basis, y0, self.W_
        )[0]
        self._out_shape = (3, y0.shape[0])
        self._set_goal(goal)
        # The state at t = 0 through the compiled step itself (compiled here, not in a step).
        out = np.empty(self._out_shape)
        forcing_step(self._e, out, 0.0)
        _FORCING_STEP.resolve()
        self._steps = PooledStep(y0.shape[0], _FORCING_STEP, self._e)
        # Variant.step takes the pooled call directly only for this class's own _step: a
        # subclass overriding _step (docs/plugins.md §2) is stepped through it
        self._regular = None if hook_replaced(self, _OWN_STEP) else self._steps
        return State(0.0, 0.0, out[0], out[1], out[2])

    @property
    def _z(self) -> FloatArray:
        """The rows of the execution's packed vector (a view, made again after a copy)."""
        return state_rows(self._e, self._out_shape[1])

    def _step_limit(self) -> float:
        """At most ``MAX_SUBSTEPS`` Euler sub-steps of ``h_max`` (docs/method.md §2)."""
        return substep_limit(self._h_max)

    def _set_goal(self, goal: FloatArray) -> None:
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        Ks = self.spatial_scaling.matrix(self.gd_ - self.yd0_, goal - self._y0)
        self._g, self.Ks_ = goal, Ks
        self._z[ROWS.g] = goal
        self._z[ROWS.kst : ROWS.kst + goal.shape[0]] = Ks.T

    # ----------------------------------------------------------------- step
    def _measure(self, y: FloatArray, dy: FloatArray | None) -> None:
        """Phase stopping: the next step's clock runs at ``1 / (1 + a_e ||y_m - y||^2)``."""
        e2 = float(np.sum((y - self._z[ROWS.y]) ** 2))
        self._rate = 1.0 / (1.0 + self._gain * e2)
        if self._rate != 1.0:  # the clocks part: no more regular steps in this execution
            self._regular = None

    def _step(self, dt: float, changes: Changes) -> State:
        if changes.goal is not None:
            self._set_goal(changes.goal)
        # One compiled call (docs/method.md §2): Euler (sub-)steps, phase, gating, kernels, forcing.
        if self._rate == 1.0 and self._time is None:  # never slowed: the two clocks agree
            return self._steps.step(self, dt)
        rate, self._rate = self._rate, 1.0
        if self._time is None:
            self._time = self._steps.t
        self._time += dt
        # Phase stopping (docs/method.md §2.1): the system runs dt * rate on its own clock;
        # in the execution's time its velocity is rate * dy (and acceleration rate^2 * ddy).
        state = self._steps.take(self._time, 0.0)  # a pooled state, as the regular step's
        out = self._steps.rows
        state.s = forcing_step(self._e, out, dt * rate)
        out[1] *= rate
        out[2] *= rate * rate
        return state


class ClassicalDMP(ForcingTermDMP):
    """Classical DMP (Ijspeert et al. 2013): diagonal scaling, Gaussian kernels, linear gating."""

    name = "dmp"
    label = "DMP"


#: The family's own ``_step``, recorded at import: a regular step runs instead of it only
#: while it is the hook in force (:func:`~dmpbench.variants.state_pool.hook_replaced`).
_OWN_STEP = ForcingTermDMP.__dict__["_step"]
