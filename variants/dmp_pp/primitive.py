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

This module holds the class, its fit, start, step hook and reverse motion; the rest is
split by responsibility: the shared state and packed arrays (:mod:`.cycle_arrays`), the
constraint batches and ledger (:mod:`.constraints`), goal changes and re-timing
(:mod:`.goal_change`), the interpreted cycle and the measured state
(:mod:`.state_constraints`), the integration and the regular cycle (:mod:`.online_step`)
and the via-point groups (:mod:`.via_placement`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..compiled import dmp_pp_cycle, late_goal, phase_search, rls, via_cycle, via_event
from ..compiled.dmp_pp_cycle import (
    CFG,
    NEEDS_RETIME,
    VEC,
    acceleration,
    kernel_rows,
)
from ..compiled.entry_points import warm
from ..core.canonical import CanonicalSystem, LinearPhase, canonical_gains
from ..core.dynamics import euler_step_bound, spring_damper, substep_limit
from ..core.gmp import GMP, acceleration_prior
from ..core.inputs import integer_at_least
from ..core.scaling import Scaling, make_scaling
from ..interface import Changes, Demo, FloatArray, State, per_instance
from ..requests import refuses_goals_only_without_plain_goal
from ..state_pool import hook_replaced
from .cycle_pool import ONLINE_CYCLE
from .late_goal import LATE_GOAL_POLICIES, peak_acceleration
from .tolerances import PAPER_TOLERANCES, SIMULATION_TOLERANCES, Tolerances, resolve_tolerances
from .via_event_step import VIA_EVENT_CYCLE, EventMethodStep, ViaEventStep
from .via_groups import ViaPointsLeftOut

__all__ = [
    "PAPER_TOLERANCES",
    "SIMULATION_TOLERANCES",
    "DMPPlusPlus",
    "Tolerances",
    "ViaPointsLeftOut",
]


class DMPPlusPlus(ViaEventStep):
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
        self._reversing = False  # set by start and reverse

    # ------------------------------------------------------------------ fit
    def _fit(self, demo: Demo) -> None:
        # the machine code of the cycle, the phase search, the RLS, the re-timing's
        # prediction and the via-point events: loaded (or compiled) here, not in a step
        warm(dmp_pp_cycle, phase_search, rls, late_goal, via_event, via_cycle)
        ONLINE_CYCLE.resolve()
        VIA_EVENT_CYCLE.resolve()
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
        self._grid = np.linspace(0.0, 1.0, self.prior_grid)
        self._ddphi_grid = self.basis_.derivatives(self._grid)[2]
        self._event_scratch = None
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
        self._groups = {}
        self._ledger = {} if self.record_constraints else None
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
        self._set_acceleration_rows(sd)
        self._vec[VEC.gw] = gw
        self._restart_phase()
        if self.execution == "online":  # the first call of the compiled cycle: here, not in step
            acceleration(self.W, self._kern, self._vec, self._cfg, self._phase.x)
            self._acc_valid = True
            # Variant.step calls the online cycle (OnlineStep) without _step, unless the
            # ledger or a subclass's own _step needs the hook (docs/performance.md §4.1)
            if self._ledger is None and not hook_replaced(self, _OWN_STEP):
                cls = type(self)
                # ... and the via-point events in one compiled call, unless a hook of their
                # interpreted path is replaced (ViaEventStep)
                own = not any(hook_replaced(self, f, name) for name, f in _EVENT_HOOKS.items())
                event = cls._regular_event if own else None
                if own:
                    self._prepare_events(n)
                self._regular = EventMethodStep(cls._regular_step, cls._regular_moved, event)
        return State(0.0, self._phase.s, self._y.copy(), self._dy.copy(), np.zeros(n))

    def _step_limit(self) -> float:
        """At most ``MAX_SUBSTEPS`` sub-steps of the stable Euler step (docs/method.md §5.11)."""
        return substep_limit(self._h_max)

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

    @refuses_goals_only_without_plain_goal  # _reverse clears _plain_goal
    def _check_change_allowed(self, request: str) -> None:
        """Refuse goal and via-point requests while reversing (the weights are frozen)."""
        if self._reversing:  # set from the constructor on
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
            # the whole cycle in one compiled call, in the pool's frame (_n_state numbers the
            # ledger's keys only: without a ledger, as in the regular cycle, nothing counts)
            state = self._pool.cycle(
                self.W,
                self.P,
                self._kern,
                self._vec,
                self._cfg,
                self._phase.x,
                changes.goal,
                self._acc_valid,
                dt,
            )
            if state is None:  # the goal change needs a retime: then the step
                self._after_goal_change(NEEDS_RETIME)
                return self._advance(dt)
            self._acc_valid = True
            return state
        else:
            self._cycle_update(changes.goal)
        for name, (points, phases) in changes.added.items():
            self._add_group(name, points, phases)
        return self._advance(dt)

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
        self._regular = None  # the reverse motion steps through _step (_advance)
        self._plain_goal = False  # set_goal's generic path: _check_change_allowed refuses
        s0 = self._phase.s
        self._phase = CanonicalSystem(*self._canonical_gains)
        self._phase.reset(duration, s0=min(s0, 1.0), reverse=True)
        kernel_rows(self._kern, self._cfg, self._phase.s)
        self._acc_valid = False
        self._goal = self._from_weight_space(self._phi0 @ self.W)
        st = self.state
        return State(st.t, self._phase.s, st.y.copy(), st.dy.copy(), st.ddy.copy())


#: The family's own ``_step``, recorded at import: a regular step runs instead of it only
#: while it is the hook in force (:func:`~dmpbench.variants.state_pool.hook_replaced`).
_OWN_STEP = DMPPlusPlus.__dict__["_step"]
#: The hooks of the interpreted via-point event, recorded at import: the event cycle runs
#: instead of them only while each is the family's own (every method the interpreted event
#: calls that a subclass could replace).
_EVENT_HOOKS = {
    name: getattr(DMPPlusPlus, name)
    for name in (
        "_peek_changes",
        "_commit_changes",
        "_add_group",
        "_remove_group",
        "_cycle_update",
        "_to_weight_space",
        "_searched_group",
        "_search_and_place",
        "_event_arrays",
        "_place_near_limit",
        "_placeable",
        "_apply",
        "_advance",
    )
}
