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

recursively (eqs. (12)-(15)) with :func:`dmpbench.variants.core.rls.rls_update`:

* init (docs/method.md §5.8): position/velocity/acceleration at s = 0 and s = 1;
* each cycle (docs/method.md §5.9): downdate the previous final position, then add the
  current position and velocity at s and the acceleration at the previous
  phase (the current-state constraints, never removed) and the new final
  position.  When the goal did not change, the downdate and the re-added final
  position cancel exactly (Theorem 5) and both are skipped;
* via-point groups (docs/method.md §5.10): removal by downdate, backward phase search
  against the updated reference, addition as one batch.

A goal move the paper's update cannot follow (late in the motion or after its
end) re-times the remainder instead (``late_goal="retime"``, docs/method.md §5.13;
``"paper"`` keeps the literal update).

Position constraint values are mapped to weight space by
``z <- K_s^-1 (z - y_0) + yhat_d0``; velocities and accelerations by ``K_s^-1``.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

from ..compiled import dmp_pp_cycle, late_goal, phase_search, rls
from ..compiled.dmp_pp_cycle import (
    CFG,
    CLOCK,
    KERN,
    NEEDS_RETIME,
    VEC,
    acceleration,
    advance,
    change_goal,
    kernel_rows,
    online_cycle,
    remember_phase,
    state_rows,
)
from ..compiled.entry_points import warm
from ..compiled.late_goal import FOLLOWS
from ..core.canonical import CanonicalSystem, LinearPhase, canonical_gains
from ..core.dynamics import euler_step_bound, spring_damper, substep_limit
from ..core.gmp import GMP, acceleration_prior
from ..core.inputs import integer_at_least
from ..core.phase_search import GMPPath, search_phases
from ..core.reference import PhaseReferenceVariant
from ..core.rls import replace_values, rls_update, rls_update_satisfied
from ..core.scaling import Scaling, make_scaling
from ..interface import Changes, Demo, FloatArray, State, as_vector, per_instance
from ..state_pool import StatePool
from .late_goal import LATE_GOAL_POLICIES, peak_acceleration, plan_remainder
from .tolerances import PAPER_TOLERANCES, SIMULATION_TOLERANCES, Tolerances, resolve_tolerances
from .via_groups import VIA_ACCELERATION_LIMIT, ViaPointGroup, inside_search

__all__ = [
    "PAPER_TOLERANCES",
    "SIMULATION_TOLERANCES",
    "DMPPlusPlus",
    "Tolerances",
    "ViaPointsLeftOut",
]


class ViaPointsLeftOut(UserWarning):
    """Via-points a DMP++ execution cannot meet without a jump were left out (§5.10)."""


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
    late_goal : {"retime", "paper"}
        What a goal change does when the paper's update cannot follow it
        (docs/method.md §5.13): ``"retime"`` (default) re-times the rest of the
        motion so that the goal is reached with the acceleration bounded by
        the demonstrated one; ``"paper"`` always applies the paper's update
        (late moves are then followed only in part).
    late_goal_tol : float
        Undelivered part of the goal moves (task-space distance) above which
        ``"retime"`` takes over from the paper's update (1e-4, in the units of the
        positions).  Only the online execution re-times: with
        ``execution="reference"`` the output is the reference itself, and a goal
        change moves it at once.
    """

    name = "dmp_pp"
    label = "DMP++"
    basis_parameter = "n_kernels"

    @per_instance(frozenset({"online_goal", "via_points", "reverse"}))
    def capabilities(self) -> frozenset[str]:
        """The declared capabilities, with ``measured_state`` when ``adapt_to_state``."""
        declared: frozenset[str] = type(self).capabilities
        return declared | {"measured_state"} if self.adapt_to_state else declared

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
        late_goal: str = "retime",
        late_goal_tol: float = 1e-4,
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
        if late_goal not in LATE_GOAL_POLICIES:
            raise ValueError(f"late_goal must be 'retime' or 'paper', got {late_goal!r}")
        if not (np.isfinite(late_goal_tol) and late_goal_tol > 0):
            raise ValueError(f"late_goal_tol must be a finite number > 0, got {late_goal_tol!r}")
        self.late_goal = late_goal
        self.late_goal_tol = float(late_goal_tol)
        self.d1, self.d2, self.k2 = self._canonical_gains = canonical_gains(d1, d2, k2)
        self._h_max = euler_step_bound(self.K, self.D)
        self._W_whole: FloatArray | None = None  # weights before a re-timing (§5.13)

    # ------------------------------------------------------------------ fit
    def _fit(self, demo: Demo) -> None:
        # the machine code of the cycle, the phase search, the RLS and the re-timing's
        # prediction: loaded (or compiled) here, not in a step
        warm(dmp_pp_cycle, phase_search, rls, late_goal)
        self.gmp_ = GMP.fit(demo, self.n_kernels, self.kernel_width)
        self.basis_ = self.gmp_.basis
        self.W0_ = self.gmp_.W.copy()
        self.P0_ = acceleration_prior(self.basis_, self.metric, self.prior_grid, self.prior_reg)
        self._p0_max = float(np.linalg.eigvalsh(self.P0_)[-1])  # P <= P_0 bounds (§5.13)
        self.yd0_ = self.gmp_.y0
        self.gd_ = self.gmp_.goal
        phi1, dphi1, ddphi1 = self.basis_.derivatives(1.0)
        phi0, dphi0, ddphi0 = self.basis_.derivatives(0.0)
        self._phi0, self._dphi0, self._ddphi0 = phi0, dphi0, ddphi0
        self._phi1, self._dphi1, self._ddphi1 = phi1, dphi1, ddphi1
        self._grid = np.linspace(0.0, 1.0, self.prior_grid)
        self._ddphi_grid = self.basis_.derivatives(self._grid)[2]
        if hasattr(self, "W"):
            del self.W
        self._W_whole = None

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
        self._start_arrays(y0)
        # After a re-timed late goal move (§5.13) W covers only the remainder: warm-start
        # from the weights of the whole motion as they were before the first re-timing.
        previous = getattr(self, "_W_whole", None)
        if previous is None:
            previous = getattr(self, "W", None)
        self.W = previous.copy() if self.warm_start and previous is not None else self.W0_.copy()
        self.P = self.P0_.copy()
        self._W_prior = self.W.copy()
        self._groups: dict[str, ViaPointGroup] = {}
        self._ledger: dict[Any, tuple[FloatArray, FloatArray, float]] | None = (
            {} if self.record_constraints else None
        )
        self._n_state = 0
        self._reversing = False
        self._measured: tuple[FloatArray, FloatArray] | None = None
        self._phase = (
            CanonicalSystem(*self._canonical_gains) if self.execution == "online" else LinearPhase()
        )
        self._phase.reset(duration)
        sd = self._phase.sdot
        # Init batch (docs/method.md §5.8, eqs. (11b), (11c)): state at s = 0 and s = 1.
        gw = self._to_weight_space(goal)
        zeros = np.zeros(n)
        self._apply(*self._endpoint_batch(self._to_weight_space(y0), zeros, zeros, gw, sd))
        self._a_ref = self._cfg[CFG.a_ref] = max(
            peak_acceleration(self._ddphi_grid, self.W, self._scaling_T()) * sd * sd, 1e-12
        )
        self._retimed = False
        self._W_whole = None
        self._rest_rows = self._acceleration_rows(sd)
        self._vec[VEC.gw] = gw
        self._restart_phase()
        if self.execution == "online":  # the first call of the compiled cycle: here, not in step
            acceleration(self.W, self._kern, self._vec, self._Ks, self._cfg, self._phase.x)
            self._acc_valid = True
        return State(0.0, self._phase.s, self._y.copy(), self._dy.copy(), np.zeros(n))

    def _step_limit(self) -> float:
        """At most ``MAX_SUBSTEPS`` sub-steps of the stable Euler step (docs/method.md §5.11)."""
        return substep_limit(self._h_max)

    def _start_arrays(self, y0: FloatArray) -> None:
        """The packed arrays of the compiled cycle (compiled/dmp_pp_cycle.py) for one execution."""
        n, N = y0.shape[0], self.basis_.n_kernels
        self._vec = VEC.zeros(n)
        self._vec[VEC.y] = y0
        self._vec[VEC.y0] = y0
        self._vec[VEC.yd0] = self.yd0_
        self._vec[VEC.k_offset] = self.K * self._offset
        self._Ks = np.ascontiguousarray(np.stack([self._KsT, self._KsinvT]))
        self._kern = KERN.zeros(N)
        self._kern[KERN.phi1] = self._phi1
        self._H = np.empty((N, 3))
        self._clock = CLOCK.zeros()
        self._pool = StatePool(n)
        basis = self.basis_
        centers, h, eps, trunc = basis.params
        self._centers = centers
        self._r_state = np.array(self.tol.state)
        eps_p, eps_v, eps_a = self.tol.state
        self._cfg = CFG.pack(
            k=self.K,
            d=self.D,
            eps_p=eps_p,
            eps_v=eps_v,
            eps_a=eps_a,
            eps_f=self.tol.final[0],
            tol=self.late_goal_tol,
            a_ref=0.0,  # set by start (the reference's own peak acceleration)
            p0_max=self._p0_max,
            h_max=self._h_max,
            identity=self._identity_scaling,
            retime=self.late_goal == "retime",
            grid=self.prior_grid,
            h=h,
            neps=eps,
            trunc=trunc,
            smin=basis.s_min,
            smax=basis.s_max,
        )
        self._acc_valid = False

    # Rows of the packed arrays, as views made on each access (a view kept as an attribute
    # would be copied apart from its array by copy.deepcopy or pickle).
    @property
    def _y(self) -> FloatArray:
        return self._vec[VEC.y]

    @property
    def _dy(self) -> FloatArray:
        return self._vec[VEC.dy]

    @property
    def _acc_row(self) -> FloatArray:
        return self._vec[VEC.acc]

    @property
    def _cur(self) -> FloatArray:
        """``[phi; phi'; phi'']`` at the current phase (rows of ``_kern``)."""
        return self._kern[KERN.phi : KERN.ddphi + 1]

    def _restart_phase(self) -> None:
        """Kernel rows at the phase's start, which is also the previous phase of the first cycle."""
        kernel_rows(self._kern, self._centers, self._cfg, self._phase.s)
        remember_phase(self._kern, self._phase.x, self._clock)
        self._vec[VEC.undelivered] = 0.0  # goal moves the paper's updates left undone (§5.13)
        self._acc_valid = False

    # ------------------------------------------------------------- helpers
    def _to_weight_space(self, z: FloatArray) -> FloatArray:
        """Map a position (n,) or positions (L, n) to weight space."""
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        return (z - self._y0) @ self._KsinvT + self.yd0_

    def _from_weight_space(self, w: FloatArray) -> FloatArray:
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        return (w - self.yd0_) @ self._KsT + self._y0

    def _endpoint_batch(
        self, yw: FloatArray, vw: FloatArray, aw: FloatArray, gw: FloatArray, sd: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, list[Any]]:
        """The init batch (docs/method.md §5.8): ``(yw, vw, aw)`` at s = 0, ``(gw, 0, 0)`` at 1.

        Values in weight space; velocities and accelerations in time units at the
        phase speed ``sd`` (with ``sddot = 0``, as at the start of a motion).
        """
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
        zeros = np.zeros_like(gw)
        Z = np.vstack([yw, vw, aw, zeros, zeros, gw])
        ti, tf = self.tol.initial, self.tol.final
        r = np.array([ti[0], ti[1], ti[2], tf[1], tf[2], tf[0]])
        return H, Z, r, ["init_p", "init_v", "init_a", "final_v", "final_a", "final_p"]

    def _acceleration_rows(self, sd: float) -> FloatArray:
        """Rows whose products with ``W`` are the reference's accelerations (docs/method.md §5.13).

        ``phi''(s_j) sdot^2`` on the prior grid's phases, then the phase tail's braking
        at ``s = 1``, ``phi'(1) d2 sdot`` (``sddot = -d2 sdot`` there, so a reference
        arriving with speed ``y_s'(1)`` accelerates by ``y_s'(1) d2 sdot``).
        """
        rows = np.vstack([self._ddphi_grid * (sd * sd), self._dphi1 * (self.d2 * sd)])
        # _rest_norms[j] = the largest norm of rows[j:] (a bound for paper_update_effect)
        norms = np.sqrt((rows * rows).sum(axis=1))
        self._rest_norms = np.ascontiguousarray(np.maximum.accumulate(norms[::-1])[::-1])
        return rows

    def _scaling_T(self) -> FloatArray | None:
        """``K_s^T``, or None when ``K_s = I`` (the fast paths skip the product)."""
        return None if self._identity_scaling else self._KsT

    def _apply(
        self, H: FloatArray, Z: FloatArray, r: FloatArray, keys: list[Any] | None = None
    ) -> None:
        rls_update(self.W, self.P, H, Z, r)
        self._acc_valid = False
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
        """Assigned phases of the active via-point groups (of their points in use)."""
        return {k: g.phases.copy() for k, g in self._groups.items()}

    @property
    def via_point_indices(self) -> dict[str, npt.NDArray[np.intp]]:
        """Which points of each group are in use, as positions in the group as set.

        Points with searched phases that the remaining path cannot meet are left out
        (docs/method.md §5.10), and so are points passed before a re-timing (§5.13);
        :attr:`via_point_phases` lists the phases of these points, in this order.
        """
        return {k: g.index.copy() for k, g in self._groups.items()}

    @property
    def constraint_prior(self) -> tuple[FloatArray, FloatArray]:
        """``(W, P)`` the active constraints are applied to: ``(W_0, P_0)`` at :meth:`start`.

        After a re-timed late goal move (docs/method.md §5.13) the prior weights are those
        of the remainder, ``W_r``, with ``P_0``.
        """
        self._require_started()
        return self._W_prior.copy(), self.P0_.copy()

    def active_constraints(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The net set of active constraints ``(H (N, m), Z (m, n), r (m,))``.

        Needs ``record_constraints=True``.  Applying them in one batch to
        :attr:`constraint_prior` (:func:`dmpbench.variants.core.rls.batch_solution`) gives the
        current weights (paper Theorem 2).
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

    def _measure(self, y: FloatArray, dy: FloatArray | None) -> None:
        """A closed-loop step's measurement, as :meth:`set_measured_state` (``adapt_to_state``).

        Without a measured velocity the velocity of the current state stands in
        (so only the position constraint can change).  The reference execution
        and a reverse motion have no state constraints: they ignore it.
        """
        if self.execution != "online" or self._reversing:
            return
        self.set_measured_state(y, self.state.dy if dy is None else dy)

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
        if self.execution == "reference":
            if changes.goal is not None:
                self._move_final_position(self._to_weight_space(changes.goal))
        elif self._ledger is None and self._measured is None and not changes.added:
            return self._online_cycle(dt, changes.goal)  # the whole cycle in one compiled call
        else:
            self._cycle_update(changes.goal)
        for name, (points, phases) in changes.added.items():
            self._add_group(name, points, phases)
        return self._advance(dt)

    def _online_cycle(self, dt: float, goal: FloatArray | None) -> State:
        """:func:`~.dmp_pp_cycle.online_cycle`: state constraints, goal, eq. (1), Euler, phase."""
        moved = goal is not None
        if moved:
            self._vec[VEC.goal] = goal
        self._n_state += 1
        status = online_cycle(
            self.W,
            self.P,
            self._kern,
            self._centers,
            self._vec,
            self._Ks,
            self._cfg,
            self._clock,
            self._phase.x,
            self._rest_rows,
            self._rest_norms,
            moved,
            self._acc_valid,
            dt,
        )
        if status == NEEDS_RETIME:
            self._after_goal_change(status)
            return self._advance(dt)
        if status < 0:
            raise np.linalg.LinAlgError(
                f"singular innovation matrix S in the RLS update (info={-status})"
            )
        self._acc_valid = True
        return self._state_now()

    def _state_now(self) -> State:
        """The state after a step: ``y, y', y''`` are the rows of a copy of ``vec[y:acc+1]``."""
        pool = self._pool
        state = pool.take(self._clock.item(CLOCK.t), self._phase.x.item(0))
        pool.rows[...] = self._vec[VEC.y : VEC.acc + 1]
        return state

    def _cycle_update(self, goal: FloatArray | None) -> None:
        """docs/method.md §5.9 / eqs. (12)-(15): downdate the old target, add state and new target.

        Current-state constraints (11e): position and velocity at the current
        ``(s, sdot)`` and acceleration at the previous ``(s_prev, sdot_prev, 0)``,
        valued with the current weights (or the measured state, when adapting).
        The pieces of :func:`~.dmp_pp_cycle.online_cycle`, for the modes that need
        Python between them (the ledger, the measured state, groups added).
        """
        H = self._H
        x = self._phase.x
        state_rows(self._kern, x, self._clock, H)
        keys = None
        if self._ledger is not None:
            k = self._n_state
            keys = [("state_p", k), ("state_v", k), ("state_a", k)]
        self._n_state += 1
        if self._measured is not None:
            Z = H.T @ self.W
            self._use_measured_state(Z)
            self._apply(H, Z, self._r_state, keys)
        else:
            # Valued with the current weights W_{i-1}, the constraints have zero
            # residual: eq. (14a) leaves W unchanged and only P shrinks (eq. (14b)).
            rls_update_satisfied(self.P, H, self._r_state)
            if keys is not None:
                self._record(H, H.T @ self.W, self._r_state, keys)
        remember_phase(self._kern, x, self._clock)
        if goal is not None:
            # After the state constraints (batches commute: Theorems 2, 5), so the
            # rank-1 replacement uses the final P_i.
            self._change_goal(goal)

    def _change_goal(self, goal: FloatArray) -> None:
        """The paper's final-position update, or a re-timed remainder when it cannot follow.

        docs/method.md §5.13: with ``late_goal="retime"`` the update's effect is
        predicted first (:func:`~dmpbench.variants.dmp_pp.late_goal.paper_update_effect`);
        if it would leave more than ``late_goal_tol`` of the goal moves undelivered, or
        jolt the acceleration, the rest of the motion is re-timed instead.
        """
        self._vec[VEC.goal] = goal
        verdict = change_goal(
            self.W,
            self.P,
            self._kern,
            self._vec,
            self._Ks,
            self._cfg,
            self._phase.x,
            self._rest_rows,
            self._rest_norms,
        )
        self._after_goal_change(verdict)

    def _after_goal_change(self, verdict: int) -> None:
        """Record a followed goal change, or re-time the remainder (``verdict`` != FOLLOWS)."""
        if verdict != FOLLOWS:
            self._retime_remainder(self._vec[VEC.gw_new].copy())
            return
        self._acc_valid = False
        if self._ledger is not None:
            self._ledger["final_p"] = (
                self._phi1.copy(),
                self._vec[VEC.gw].copy(),
                self.tol.final[0],
            )

    def _move_final_position(self, gw: FloatArray, Ph: FloatArray | None = None) -> None:
        """Downdate the old final position and add the new one ``gw`` (eqs. (12)-(15)).

        Done as the exact rank-1 value replacement of
        :func:`dmpbench.variants.core.rls.replace_values` (P is unchanged by the pair);
        ``gw`` is the goal in weight space, ``Ph`` is ``P phi(1)`` when the caller has it.
        """
        rf = self.tol.final[0]
        replace_values(self.W, self.P, self._phi1, gw - self._vec[VEC.gw], rf, Ph)
        self._acc_valid = False
        self._vec[VEC.gw] = gw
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
            path = GMPPath(self.basis_, self.W, metric=self._scaling_T())
            phases = search_phases(path, zw, self._phase.s, self.n_search, backward=True)
            index = self._placeable(phases, zw)
            if index.size < points.shape[0]:
                left = sorted(set(range(points.shape[0])) - set(index.tolist()))
                warnings.warn(
                    f"dmp_pp: via-point group {name!r}: points {left} left out, the "
                    "remaining path cannot meet them without a jump (docs/method.md §5.10); "
                    "via_point_indices lists the points in use",
                    ViaPointsLeftOut,
                    stacklevel=4,
                )
            phases, zw = phases[index], zw[index]
        else:
            index = np.arange(points.shape[0])
        H = self.basis_.values(phases).T.copy()
        r = np.full(index.size, self.tol.via)
        if r.size:
            self._apply(H, zw, r, keys=[("via", name, j) for j in index])
        self._groups[name] = ViaPointGroup(phases.copy(), H, zw, r, index)

    def _placeable(self, phases: FloatArray, zw: FloatArray) -> npt.NDArray[np.intp]:
        """The searched points that can be met without a jump (docs/method.md §5.10).

        Points whose search ended at its interval's end are left out
        (:func:`~.via_groups.inside_search`); the group is refused whole if the others
        would raise the reference's peak acceleration over the rest of the motion above
        ``VIA_ACCELERATION_LIMIT a_ref`` (predicted on copies of ``W`` and ``P``).
        """
        keep = np.flatnonzero(inside_search(phases, self._phase.s))
        if keep.size == 0:
            return keep
        W, P = self.W.copy(), self.P.copy()
        H = self.basis_.values(phases[keep]).T.copy()
        rls_update(W, P, H, zw[keep], np.full(keep.size, self.tol.via))
        ph = self._phase
        sd = ph.sdot_d if isinstance(ph, CanonicalSystem) else ph.sdot
        rows = self._ddphi_grid[int(np.searchsorted(self._grid, ph.s)) :]
        peak = peak_acceleration(rows, W, self._scaling_T()) * sd * sd
        return keep if peak <= VIA_ACCELERATION_LIMIT * self._a_ref else keep[:0]

    def _remove_group(self, name: str) -> None:
        g = self._groups.pop(name)
        if g.r.size:  # a group whose points were all passed before a re-timing has none
            self._apply(g.H, g.Z, -g.r, keys=[("via", name, j) for j in g.index])

    def _retime_remainder(self, gw: FloatArray) -> None:
        """Re-time the rest of the motion towards the goal ``gw`` (docs/method.md §5.13).

        The prior reference on ``[s, 1]`` (the execution's prior: ``W_0``, the previous
        remainder's prior, or with ``warm_start`` the previous execution's adapted weights)
        becomes the prior ``W_r`` of a new execution over the whole phase
        (:func:`.late_goal.plan_remainder`), with
        ``P = P_0``; the init batch pins the current state at ``s = 0`` and the
        new goal at ``s = 1``, and the via-points not yet passed are re-added at
        their phases mapped onto the new execution.  Its duration is the time
        left, lengthened until the plan's peak acceleration is within the
        reference's own (at most the whole duration).
        """
        assert isinstance(self._phase, CanonicalSystem)  # re-timing is online-only
        s_now = min(max(self._phase.s, 0.0), 1.0)
        T_left = (1.0 - s_now) / self._phase.sdot_d
        yw = self._to_weight_space(self._y)
        acc = self._acc_row.copy() if self._acc_valid else self._acceleration()
        vw, aw = self._dy @ self._KsinvT, acc @ self._KsinvT
        stretch = 1.0 / (1.0 - s_now) if s_now < 1.0 else None
        groups = {name: g.future(s_now, stretch, self.basis_) for name, g in self._groups.items()}
        # The un-adapted prior's remainder, not the adapted W's: the adapted weights carry
        # the goals and via-points of the past, which would outlive their removal and
        # accumulate over repeated re-timings (docs/method.md §5.13, "Long executions").
        W_r, W, P, T, via_kept = plan_remainder(
            self.basis_,
            self._W_prior,
            self.P0_,
            s_now,
            self._grid,
            lambda sd: self._endpoint_batch(yw, vw, aw, gw, sd)[:3],
            [(g.H, g.Z, g.r) for g in groups.values() if g.r.size],
            self._ddphi_grid,
            self._scaling_T(),
            (T_left, self.duration, self._a_ref, self._phase.shortest_duration()),
            VIA_ACCELERATION_LIMIT * self._a_ref,
        )
        if not via_kept:  # the plan cannot meet them (docs/method.md §5.10): left out
            if any(g.index.size for g in groups.values()):
                warnings.warn(
                    f"dmp_pp: the re-timed remainder leaves out the via-points of "
                    f"{sorted(groups)}: meeting them would exceed {VIA_ACCELERATION_LIMIT:g} "
                    "times the demo's peak acceleration (docs/method.md §5.10)",
                    ViaPointsLeftOut,
                    stacklevel=4,
                )
            groups = {name: g.future(s_now, None, self.basis_) for name, g in groups.items()}
        if self._W_whole is None:
            self._W_whole = self.W.copy()
        self.W, self.P = W, P
        self._W_prior = W_r
        self._groups = groups
        self._vec[VEC.gw] = gw
        self._retimed = True
        self._phase = CanonicalSystem(*self._canonical_gains)
        self._phase.reset(T)
        sd = self._phase.sdot
        self._rest_rows = self._acceleration_rows(sd)
        self._restart_phase()
        if self._ledger is not None:
            self._ledger.clear()
            self._record(*self._endpoint_batch(yw, vw, aw, gw, sd))
            for name, g in groups.items():
                self._record(g.H, g.Z, g.r, [("via", name, j) for j in g.index])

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
        """Eq. (1) with the updated weights, then Euler and phase steps (docs/method.md §5.11).

        Online (and reversing): :func:`~.dmp_pp_cycle.advance`.  The reference
        execution outputs the reference at ``s = t/T_f``.
        """
        ph = self._phase
        clock = self._clock
        if self.execution == "reference" and not self._reversing:
            ph.step(dt)
            clock[CLOCK.t] += dt
            kernel_rows(self._kern, self._centers, self._cfg, ph.s)
            ys, dys, ddys = self._reference_now()
            self._y[:], self._dy[:] = ys, dys
            return State(float(clock[CLOCK.t]), ph.s, ys.copy(), dys.copy(), ddys)
        advance(
            self.W,
            self._kern,
            self._centers,
            self._vec,
            self._Ks,
            self._cfg,
            ph.x,
            clock,
            self._acc_valid,
            dt,
        )
        self._acc_valid = True  # applied at the next step unless W changes
        return self._state_now()

    def _acceleration(self) -> FloatArray:
        """Eq. (1) at the current state (:func:`~.dmp_pp_cycle.acceleration`), a copy."""
        acceleration(self.W, self._kern, self._vec, self._Ks, self._cfg, self._phase.x)
        self._acc_valid = True
        return self._acc_row.copy()

    # -------------------------------------------------------------- reverse
    def _reverse(self, duration: float) -> State:
        """Retrace the adapted path backwards (weights frozen; phase 1 -> 0).

        The accumulated current-state constraints pin the reference to the
        executed path, so following it with decreasing phase retraces it.
        """
        if self._retimed:
            raise RuntimeError(
                "dmp_pp: reverse() after a re-timed late goal move is not supported (the "
                "weights describe only the motion since the move; docs/method.md §5.13); "
                "construct DMPPlusPlus(late_goal='paper') to reverse such a motion"
            )
        self._reversing = True
        s0 = self._phase.s
        self._phase = CanonicalSystem(*self._canonical_gains)
        self._phase.reset(duration, s0=min(s0, 1.0), reverse=True)
        kernel_rows(self._kern, self._centers, self._cfg, self._phase.s)
        self._acc_valid = False
        self._goal = self._from_weight_space(self._phi0 @ self.W)
        st = self.state
        return State(st.t, self._phase.s, st.y.copy(), st.dy.copy(), st.ddy.copy())
