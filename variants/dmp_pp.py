"""DMP++ (Sidiropoulos & Doulgeri): online recursive weight adaptation.

Implements the paper's eqs. (1), (5), (10)-(15) with Remarks 1-5 in the version
that produced the figures ([M]; docs/method.md §5); the paper's own values are
available as options.

Model (eq. (1), docs/method.md §5.1)::

    y'' = y_s'' - D (y' - y_s') - K (y - y_s)
    y_s(s) = K_s (W^T phi(s) - yhat_d0) + y_0          (translated form, K_s = I by default)

Problem solved at every control cycle i (eq. (11))::

    min_W  sum_j || W_0^T phi''(s_j) - W^T phi''(s_j) ||^2
    s.t.   initial state (11b), final state (11c), via-points (11d),
           all current and past states (11e)

recursively (eqs. (12)-(15)) with :func:`dmpbench.variants.rls.rls_update`:

* init (docs/method.md §5.8): position/velocity/acceleration at s = 0 and s = 1;
* each cycle (docs/method.md §5.9): downdate the previous final position, then add the
  current position and velocity at s and the acceleration at the previous
  phase (the current-state constraints, never removed) and the new final
  position.  When the goal did not change, the downdate and the re-added final
  position cancel exactly (Theorem 5) and both are skipped;
* via-point groups (docs/method.md §5.10): removal by downdate, backward phase search
  against the updated reference, addition as one batch.

Position constraint values are mapped to weight space by
``z <- K_s^-1 (z - y_0) + yhat_d0``; velocities and accelerations by ``K_s^-1``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .base import Changes, Demo, FloatArray, State, as_vector
from .canonical import CanonicalSystem, LinearPhase, canonical_gains
from .gmp import GMP, acceleration_prior
from .phase_search import search_phases
from .reference import PhaseReferenceVariant
from .rls import replace_values, rls_update, rls_update_satisfied
from .scaling import Scaling, make_scaling
from .tolerances import PAPER_TOLERANCES, SIMULATION_TOLERANCES, Tolerances, resolve_tolerances
from .validation import euler_step_bound, euler_substeps, integer_at_least, spring_damper

__all__ = ["PAPER_TOLERANCES", "SIMULATION_TOLERANCES", "DMPPlusPlus", "Tolerances"]


@dataclass
class _Group:
    phases: FloatArray  # (L,)
    H: FloatArray  # (N, L) position regressors
    Z: FloatArray  # (L, n) values in weight space
    r: FloatArray  # (L,)


class DMPPlusPlus(PhaseReferenceVariant):
    """DMP++: a DMP whose weights are adapted online to goal, via-point and state constraints.

    Parameters
    ----------
    n_kernels : int
        Number of Gaussian kernels ``N`` (25).
    kernel_width : float
        Kernel std scaling ``a_h`` (1.5).
    stiffness : float
        ``K`` of eq. (1) (300, [M]).
    damping : float, optional
        ``D`` of eq. (1); default ``2 sqrt(K + 10)``.
    d1, d2, k2 : float
        Canonical system gains of eq. (5) (30, 100, 2000).
    metric : {"acceleration", "velocity", "position"}
        Distance minimised in eq. (11a) (Remark 5 for "position").
    prior_grid : int
        Number of phases in [0, 1] for ``P_0`` (101, [M]).
    prior_reg : float
        Regulariser λ of ``P_0`` (0.1, [M]).
    tolerances : {"simulation", "paper"}, Tolerances or mapping
        ε per constraint type (docs/method.md §5.7): the MATLAB simulation values
        (default, reproduce the figures) or the paper's/experiments' values
        (a mapping is the :meth:`Tolerances.to_dict` form).
    n_search : int
        Samples of the backward via-point phase search (60, [M]; the paper
        suggests 80).
    scaling : {"none", "classical", "rot"} or Scaling
        Spatial scaling ``K_s`` of the reference (paper Sec. 4.2); fixed at
        :meth:`start` from the initial goal.
    execution : {"online", "reference"}
        ``"online"``: per-cycle recursive update and integration of eq. (1)
        with the canonical system (Figs. 1, 3, 4).  ``"reference"``: one init
        batch (Remark 2) and the reference output at ``s = t/T_f`` (Fig. 2).
    adapt_to_state : bool
        Use the measured state given by :meth:`set_measured_state` in the
        current-state constraints (the paper's robot-state adaptation); the
        ε of the state constraints then default to the paper's values.
    warm_start : bool
        Start each execution from the adapted weights of the previous one
        (Remark 1) instead of the trained ``W_0``.
    record_constraints : bool
        Keep the net set of active constraints (for verification against the
        one-batch solution, :meth:`active_constraints`).
    """

    name = "dmp_pp"
    label = "DMP++"
    capabilities = frozenset({"online_goal", "via_points", "reverse"})

    def __init__(
        self,
        n_kernels: int = 25,
        kernel_width: float = 1.5,
        stiffness: float = 300.0,
        damping: float | None = None,
        d1: float = 30.0,
        d2: float = 100.0,
        k2: float = 2000.0,
        metric: str = "acceleration",
        prior_grid: int = 101,
        prior_reg: float = 0.1,
        tolerances: str | Tolerances | Mapping[str, Any] = "simulation",
        n_search: int = 60,
        scaling: str | Scaling = "none",
        execution: str = "online",
        adapt_to_state: bool = False,
        warm_start: bool = False,
        record_constraints: bool = False,
    ) -> None:
        super().__init__()
        if execution not in ("online", "reference"):
            raise ValueError(f"execution must be 'online' or 'reference', got {execution!r}")
        if metric not in ("acceleration", "velocity", "position"):
            raise ValueError(
                f"unknown DMP++ metric '{metric}' (use 'acceleration', 'velocity' or 'position')"
            )
        self.K, self.D = spring_damper(stiffness, damping)
        self.stiffness, self.damping = stiffness, damping
        self.n_search = integer_at_least(n_search, "n_search", 2)
        self.tol = resolve_tolerances(tolerances, bool(adapt_to_state))
        self.tolerances = tolerances
        self.n_kernels = int(n_kernels)
        self.kernel_width = float(kernel_width)
        self.metric = metric
        self.prior_grid = int(prior_grid)
        self.prior_reg = float(prior_reg)
        self.scaling = scaling
        self.spatial_scaling = make_scaling(scaling)
        self.execution = execution
        self.adapt_to_state = bool(adapt_to_state)
        self.warm_start = bool(warm_start)
        self.record_constraints = bool(record_constraints)
        self.d1, self.d2, self.k2 = self._canonical_gains = canonical_gains(d1, d2, k2)
        self._h_max = euler_step_bound(self.K, self.D)

    # ------------------------------------------------------------------ fit
    def _fit(self, demo: Demo) -> None:
        self.gmp_ = GMP.fit(demo, self.n_kernels, self.kernel_width)
        self.basis_ = self.gmp_.basis
        self.W0_ = self.gmp_.W.copy()
        self.P0_ = acceleration_prior(self.basis_, self.metric, self.prior_grid, self.prior_reg)
        self.yd0_ = self.gmp_.y0
        self.gd_ = self.gmp_.goal
        phi1, dphi1, ddphi1 = self.basis_.derivatives(1.0)
        phi0, dphi0, ddphi0 = self.basis_.derivatives(0.0)
        self._phi0, self._dphi0, self._ddphi0 = phi0, dphi0, ddphi0
        self._phi1, self._dphi1, self._ddphi1 = phi1, dphi1, ddphi1
        if hasattr(self, "W"):
            del self.W

    # ---------------------------------------------------------------- start
    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        if self.execution == "online":
            CanonicalSystem(*self._canonical_gains).check_duration(duration)
        n = y0.shape[0]
        self.Ks_ = self.spatial_scaling.matrix(self.gd_ - self.yd0_, goal - y0)
        try:
            self.Ks_inv_ = np.linalg.inv(self.Ks_)
        except np.linalg.LinAlgError:
            raise ValueError(
                f"scaling '{self.spatial_scaling.name}' gives a singular K_s "
                f"for y0={y0}, goal={goal}"
            ) from None
        self._KsT = self.Ks_.T.copy()
        self._KsinvT = self.Ks_inv_.T.copy()
        self._identity_scaling = bool(np.array_equal(self.Ks_, np.eye(n)))
        self._offset = y0 - self.yd0_ @ self._KsT
        self._K_offset = self.K * self._offset
        self._Ht = np.empty((3, self.basis_.n_kernels))
        self._r_state = np.array(self.tol.state)
        previous = getattr(self, "W", None)
        self.W = previous.copy() if self.warm_start and previous is not None else self.W0_.copy()
        self.P = self.P0_.copy()
        self._groups: dict[str, _Group] = {}
        self._ledger: dict[Any, tuple[FloatArray, FloatArray, float]] | None = (
            {} if self.record_constraints else None
        )
        self._n_state = 0
        self._reversing = False
        self._measured: tuple[FloatArray, FloatArray] | None = None
        self._t = 0.0
        self._phase = (
            CanonicalSystem(*self._canonical_gains) if self.execution == "online" else LinearPhase()
        )
        self._phase.reset(duration)
        sd = self._phase.sdot
        # Init batch (docs/method.md §5.8, eqs. (11b), (11c)): state at s = 0 and s = 1.
        gw = self._to_weight_space(goal)
        zeros = np.zeros(n)
        H = np.column_stack(
            [
                self._phi0,
                self._dphi0 * sd,
                self._ddphi0 * sd * sd,
                self._dphi1 * sd,
                self._ddphi1 * sd * sd,
                self._phi1,
            ]
        )
        Z = np.vstack([self._to_weight_space(y0), zeros, zeros, zeros, zeros, gw])
        ti, tf = self.tol.initial, self.tol.final
        r = np.array([ti[0], ti[1], ti[2], tf[1], tf[2], tf[0]])
        self._apply(H, Z, r, keys=["init_p", "init_v", "init_a", "final_v", "final_a", "final_p"])
        self._gw = gw
        self._s_prev, self._sdot_prev = 0.0, sd
        self._y = y0.copy()
        self._dy = np.zeros(n)
        self._cur = self.basis_.stacked(self._phase.s)
        self._ddphi_prev = self._cur[2].copy()
        self._acc: FloatArray | None = None
        return State(0.0, self._phase.s, self._y.copy(), self._dy.copy(), np.zeros(n))

    # ------------------------------------------------------------- helpers
    def _to_weight_space(self, z: FloatArray) -> FloatArray:
        """Map a position (n,) or positions (L, n) to weight space."""
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        return (z - self._y0) @ self._KsinvT + self.yd0_

    def _from_weight_space(self, w: FloatArray) -> FloatArray:
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        return (w - self.yd0_) @ self._KsT + self._y0

    def _apply(
        self, H: FloatArray, Z: FloatArray, r: FloatArray, keys: list[Any] | None = None
    ) -> None:
        rls_update(self.W, self.P, H, Z, r)
        self._acc = None
        if keys is not None:
            self._record(H, Z, r, keys)

    def _record(self, H: FloatArray, Z: FloatArray, r: FloatArray, keys: list[Any]) -> None:
        """Keep the net constraint set (``record_constraints=True``)."""
        if self._ledger is not None:
            for j, key in enumerate(keys):
                if r[j] > 0:
                    self._ledger[key] = (H[:, j].copy(), Z[j].copy(), float(r[j]))
                else:
                    self._ledger.pop(key, None)

    def _phase_reference(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``y_s`` and its phase derivatives with the current weights (paper eq. (1))."""
        phi, d1, d2 = self.basis_.derivatives(s)
        return (
            self._from_weight_space(phi @ self.W),
            d1 @ self.W @ self._KsT,
            d2 @ self.W @ self._KsT,
        )

    def predicted_path(self, n: int = 40) -> FloatArray:
        """Reference positions on ``n`` phases from the current phase to 1 (Fig. 3's prediction)."""
        self._require_started()
        s = np.linspace(min(self._phase.s, 1.0), 1.0, n)
        return self._from_weight_space(self.basis_.values(s) @ self.W)

    @property
    def weights(self) -> FloatArray:
        """Current weights ``W`` (N, n) (a copy)."""
        return self.W.copy()

    @property
    def via_point_phases(self) -> dict[str, FloatArray]:
        """Assigned phases of the active via-point groups."""
        return {k: g.phases.copy() for k, g in self._groups.items()}

    def active_constraints(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The net set of active constraints ``(H (N, m), Z (m, n), r (m,))``.

        Needs ``record_constraints=True``.  Applying them in one batch to
        ``(W_0, P_0)`` (:func:`dmpbench.variants.rls.batch_solution`) gives the current
        weights (paper Theorem 2).
        """
        if self._ledger is None:
            raise RuntimeError(
                "construct DMPPlusPlus(record_constraints=True) to record constraints"
            )
        items = list(self._ledger.values())
        H = np.column_stack([h for h, _, _ in items])
        Z = np.vstack([z for _, z, _ in items])
        r = np.array([e for _, _, e in items])
        return H, Z, r

    def set_measured_state(self, y: ArrayLike, dy: ArrayLike) -> None:
        """Give the robot's measured state for the next cycle's current-state constraints.

        Only used with ``adapt_to_state=True`` (docs/method.md §5.9 step 1, optional mode):
        the measured values replace the reference's own unless they are within
        5e-4 (position) / 1e-3 (velocity) of it.
        """
        if not self.adapt_to_state:
            raise RuntimeError(
                "construct DMPPlusPlus(adapt_to_state=True) to adapt to the robot state"
            )
        self._require_started()
        n = self.n_dof
        self._measured = (as_vector(y, "measured y", n), as_vector(dy, "measured dy", n))

    def _check_change_allowed(self, request: str) -> None:
        """Refuse goal and via-point requests while reversing (the weights are frozen)."""
        if getattr(self, "_reversing", False):
            raise RuntimeError(
                f"dmp_pp: {request}() is not accepted while reversing (the reverse motion "
                "retraces the adapted path with frozen weights); start() a new execution"
            )

    # ----------------------------------------------------------------- step
    def _step(self, dt: float, changes: Changes) -> State:
        if self._reversing:
            if changes:
                raise RuntimeError(
                    "dmp_pp: goal and via-point changes are not accepted while reversing"
                )
            return self._advance(dt)
        for name in changes.removed:
            self._remove_group(name)
        if self.execution == "online":
            self._cycle_update(changes.goal)
        elif changes.goal is not None:
            self._move_final_position(changes.goal)
        for name, (points, phases) in changes.added.items():
            self._add_group(name, points, phases)
        return self._advance(dt)

    def _cycle_update(self, goal: FloatArray | None) -> None:
        """docs/method.md §5.9 / eqs. (12)-(15): downdate the old target, add state and new target.

        Current-state constraints (11e): position and velocity at the current
        ``(s, sdot)`` and acceleration at the previous ``(s_prev, sdot_prev, 0)``,
        valued with the current weights (or the measured state, when adapting).
        """
        sd = self._phase.sdot
        cur = self._cur
        Ht = self._Ht
        Ht[0] = cur[0]
        np.multiply(cur[1], sd, out=Ht[1])
        np.multiply(self._ddphi_prev, self._sdot_prev * self._sdot_prev, out=Ht[2])
        keys = None
        if self._ledger is not None:
            k = self._n_state
            keys = [("state_p", k), ("state_v", k), ("state_a", k)]
        self._n_state += 1
        if self._measured is not None:
            Z = Ht @ self.W
            self._use_measured_state(Z)
            self._apply(Ht.T, Z, self._r_state, keys)
        else:
            # Valued with the current weights W_{i-1}, the constraints have zero
            # residual: eq. (14a) leaves W unchanged and only P shrinks (eq. (14b)).
            rls_update_satisfied(self.P, Ht.T, self._r_state)
            if keys is not None:
                self._record(Ht.T, Ht @ self.W, self._r_state, keys)
        if goal is not None:
            # After the state constraints (batches commute: Theorems 2, 5), so the
            # rank-1 replacement uses the final P_i.
            self._move_final_position(goal)
        self._s_prev, self._sdot_prev = self._phase.s, sd
        self._ddphi_prev = cur[2].copy()

    def _move_final_position(self, goal: FloatArray) -> None:
        """Downdate the old final position and add the new one (eqs. (12)-(15)).

        Done as the exact rank-1 value replacement of
        :func:`dmpbench.variants.rls.replace_values` (P is unchanged by the pair).
        """
        gw = self._to_weight_space(goal)
        rf = self.tol.final[0]
        replace_values(self.W, self.P, self._phi1, gw - self._gw, rf)
        self._acc = None
        self._gw = gw
        if self._ledger is not None:
            self._ledger["final_p"] = (self._phi1.copy(), gw.copy(), rf)

    def _use_measured_state(self, Z: FloatArray) -> None:
        """Replace the reference's own p, v by the measured state unless they are close."""
        assert self._measured is not None
        y_m, dy_m = self._measured
        self._measured = None
        if np.linalg.norm(self._from_weight_space(Z[0]) - y_m) >= 5e-4:
            Z[0] = self._to_weight_space(y_m)
        vw = dy_m @ self._KsinvT
        if np.linalg.norm((Z[1] - vw) @ self._KsT) >= 1e-3:
            Z[1] = vw

    def _add_group(self, name: str, points: FloatArray, phases: FloatArray | None) -> None:
        zw = self._to_weight_space(points)
        if phases is None:
            # Backward search (docs/method.md §5.10, [M]) in task space: with
            # y_s = y0 + K_s (W^T phi - yhat_d0) and zw = K_s^-1 (y_v - y0) + yhat_d0 the
            # distance is ||K_s (W^T phi(s_k) - zw)|| (a weight-space one would differ for
            # a non-orthogonal K_s such as the classical diagonal one).
            phases = search_phases(
                lambda grid: self.basis_.values(grid) @ self.W,
                zw,
                self._phase.s,
                self.n_search,
                backward=True,
                transform=None if self._identity_scaling else lambda d: d @ self._KsT,
            )
        H = self.basis_.values(phases).T.copy()
        r = np.full(points.shape[0], self.tol.via)
        self._apply(H, zw, r, keys=[("via", name, j) for j in range(points.shape[0])])
        self._groups[name] = _Group(phases.copy(), H, zw, r)

    def _remove_group(self, name: str) -> None:
        g = self._groups.pop(name)
        self._apply(g.H, g.Z, -g.r, keys=[("via", name, j) for j in range(g.Z.shape[0])])

    def _reference_now(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(y_s, y_s', y_s'')`` at the current phase with the current weights."""
        ph = self._phase
        R = self._cur @ self.W  # f, f', f'' in weight space
        if self._identity_scaling:
            ys = R[0] + self._offset
            dR, ddR = R[1], R[2]
        else:
            R = R @ self._KsT
            ys = R[0] + self._offset
            dR, ddR = R[1], R[2]
        return ys, dR * ph.sdot, ddR * (ph.sdot * ph.sdot) + dR * ph.sddot

    def _advance(self, dt: float) -> State:
        """Eq. (1) with the updated weights, then Euler and phase steps (docs/method.md §5.11)."""
        ph = self._phase
        if self.execution == "reference" and not self._reversing:
            ph.step(dt)
            self._t += dt
            self._cur = self.basis_.stacked(ph.s)
            ys, dys, ddys = self._reference_now()
            self._y, self._dy = ys, dys
            return State(self._t, ph.s, ys.copy(), dys.copy(), ddys)
        ddy = self._acc if self._acc is not None else self._acceleration()
        n = euler_substeps(dt, self._h_max)
        if n > 1:  # dt beyond the stable Euler step: sub-steps with the weights of this cycle
            t_end, h = self._t + dt, dt / n
            for _ in range(n - 1):
                self._y = self._y + h * self._dy
                self._dy = self._dy + h * ddy
                ph.step(h)
                self._t += h
                self._cur = self.basis_.stacked(ph.s)
                ddy = self._acceleration()
            dt, self._t = h, t_end - h
        self._y = self._y + dt * self._dy
        self._dy = self._dy + dt * ddy
        ph.step(dt)
        self._t += dt
        self._cur = self.basis_.stacked(ph.s)
        self._acc = self._acceleration()  # applied at the next step unless W changes
        return State(self._t, ph.s, self._y.copy(), self._dy.copy(), self._acc.copy())

    def _acceleration(self) -> FloatArray:
        """Eq. (1) at the current state: ``y_s'' + D (y_s' - y') + K (y_s - y)``.

        With ``f^(k) = W^T phi^(k)`` the reference terms combine into one row:
        ``K y_s + D y_s' + y_s'' = K_s (c^T [f; f'; f'']) + K offset`` with
        ``c = (K, D sdot + sddot, sdot^2)``.
        """
        ph = self._phase
        sd = ph.sdot
        c = np.array([self.K, self.D * sd + ph.sddot, sd * sd])
        f = (c @ self._cur) @ self.W
        if not self._identity_scaling:
            f = f @ self._KsT
        return f + self._K_offset - self.D * self._dy - self.K * self._y

    # -------------------------------------------------------------- reverse
    def _reverse(self, duration: float) -> State:
        """Retrace the adapted path backwards (weights frozen; phase 1 -> 0).

        The accumulated current-state constraints pin the reference to the
        executed path, so following it with decreasing phase retraces it.
        """
        self._reversing = True
        s0 = self._phase.s
        self._phase = CanonicalSystem(*self._canonical_gains)
        self._phase.reset(duration, s0=min(s0, 1.0), reverse=True)
        self._cur = self.basis_.stacked(self._phase.s)
        self._acc = None
        self._goal = self._from_weight_space(self._phi0 @ self.W)
        st = self.state
        return State(st.t, self._phase.s, st.y.copy(), st.dy.copy(), st.ddy.copy())
