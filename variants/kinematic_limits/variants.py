"""The kinematic-limits variants: a reference generator under the MPC of :mod:`.mpc`.

``mpc_dmp_pp`` (DMP++ as reference, paper Fig. 5, blue curve of Fig. 6) and
``mpc_classical`` (the GMP with classical scaling, mustard curve of Fig. 6)
run :class:`LimitedVariant`: each control cycle the reference generator gives
``(y_s, ẏ_s)`` on the horizon, the QP re-plans, and a PD plant follows the
plan (docs/method.md §7; the formulation and its documented deviations are in
:mod:`dmpbench.variants.kinematic_limits.mpc`).  The limits, the settings and the QP are
re-exported here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from ..compiled import mpc_qp, phase_search
from ..compiled.entry_points import warm
from ..compiled.mpc_qp import plant_euler, plant_finish, predict_phases
from ..core.canonical import CanonicalSystem, canonical_gains
from ..core.dynamics import euler_step_bound, spring_damper
from ..core.gmp import GMP
from ..core.inputs import integer_at_least
from ..core.phase_search import search_phases
from ..core.scaling import make_scaling
from ..dmp_pp.primitive import DMPPlusPlus
from ..interface import Changes, Demo, FloatArray, State, StoppingRule, Variant
from .bounds import ORDERS, KinematicLimits, MPCFailure
from .mpc import KinematicLimitsMPC
from .settings import MPCSettings, MPCSolution, horizon_grid

__all__ = [
    "ORDERS",
    "ClassicalScalingReference",
    "DMPPlusPlusReference",
    "KinematicLimits",
    "KinematicLimitsMPC",
    "LimitedVariant",
    "MPCClassical",
    "MPCDMPPlusPlus",
    "MPCFailure",
    "MPCSettings",
    "MPCSolution",
    "ReferenceGenerator",
    "horizon_grid",
]


# --------------------------------------------------------------------------- #
# reference generators
# --------------------------------------------------------------------------- #
class ReferenceGenerator(Protocol):
    """What the limits MPC needs from a reference (docs/method.md §7: only ``y_s`` and ``ẏ_s``)."""

    def fit(self, demo: Demo) -> None: ...
    def start(self, y0: FloatArray, goal: FloatArray, duration: float) -> None: ...
    def set_goal(self, goal: FloatArray) -> None: ...
    def add_via_point(self, key: str, s: float, y: FloatArray) -> None: ...
    def remove_via_point(self, key: str) -> None: ...
    def update(self, dt: float) -> None: ...
    def reference(self, s: FloatArray, sdot: FloatArray) -> tuple[FloatArray, FloatArray]: ...


class DMPPlusPlusReference:
    """DMP++ (docs/method.md §5) as reference; via-points enter with their known phase.

    Known phases skip DMP++'s phase search (docs/method.md §5.10).
    """

    def __init__(self, **params: Any) -> None:
        self.dmp = DMPPlusPlus(**params)
        self.n_kernels = self.dmp.n_kernels

    def fit(self, demo: Demo) -> None:
        self.dmp.fit(demo)

    def start(self, y0: FloatArray, goal: FloatArray, duration: float) -> None:
        self.dmp.start(y0, goal, duration)

    def set_goal(self, goal: FloatArray) -> None:
        self.dmp.set_goal(goal)

    def add_via_point(self, key: str, s: float, y: FloatArray) -> None:
        self.dmp.set_via_points(key, y[None, :], [s])

    def remove_via_point(self, key: str) -> None:
        self.dmp.clear_via_points(key)

    def update(self, dt: float) -> None:
        """Per-cycle DMP++ update (goal, via-points, current state; docs/method.md §5.9)."""
        self.dmp.step(dt)

    def reference(self, s: FloatArray, sdot: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``y_s(s)`` and ``ẏ_s(s; ṡ)`` with the current weights."""
        pos, vel_s, _ = self.dmp.reference(s, sdot=1.0)
        return pos, vel_s * np.asarray(sdot)[:, None]


class ClassicalScalingReference:
    """GMP with classical scaling ``y_s = K_s (W^T φ - ŷ_d0) + y_0``; no via-points.

    See docs/method.md §7.
    """

    def __init__(self, n_kernels: int = 25, kernel_width: float = 1.5) -> None:
        self.n_kernels = integer_at_least(n_kernels, "n_kernels", 2)
        self.kernel_width = float(kernel_width)
        self.scaling = make_scaling("classical")

    def fit(self, demo: Demo) -> None:
        self.gmp = GMP.fit(demo, self.n_kernels, self.kernel_width)

    def start(self, y0: FloatArray, goal: FloatArray, duration: float) -> None:
        self.y0 = y0.copy()
        self.set_goal(goal)

    def set_goal(self, goal: FloatArray) -> None:
        """``K_s = diag((g - y_0)/(ĝ_d - ŷ_d0))`` with the learned endpoints."""
        self.KsT = self.scaling.matrix(self.gmp.goal - self.gmp.y0, goal - self.y0).T.copy()

    def add_via_point(self, key: str, s: float, y: FloatArray) -> None:
        return None  # ignored: only the MPC enforces via-points (docs/method.md §7)

    def remove_via_point(self, key: str) -> None:
        return None

    def update(self, dt: float) -> None:
        return None

    def reference(self, s: FloatArray, sdot: FloatArray) -> tuple[FloatArray, FloatArray]:
        phi, d1, _ = self.gmp.basis.derivatives(s)
        pos = (phi @ self.gmp.W - self.gmp.y0) @ self.KsT + self.y0
        vel = (d1 @ self.gmp.W) @ self.KsT * np.asarray(sdot)[:, None]
        return pos, vel


# --------------------------------------------------------------------------- #
# the executable variants
# --------------------------------------------------------------------------- #
@dataclass
class _Via:
    s: float
    y: FloatArray
    active: bool = False


class LimitedVariant(Variant):
    """Reference generator + kinematic-limits MPC + plant, as one :class:`Variant`.

    Each :meth:`step`: apply goal/via-point changes, activate via-points whose
    phase is within ``lookahead`` seconds (``s_v - lookahead/T_f ≤ s ≤ s_v``),
    update the reference, solve the MPC on the horizon (while ``s < 1``; the
    final state is commanded afterwards), then integrate the plant
    ``ÿ = K_p (y_mpc - y) + K_d (ẏ_mpc - ẏ) + ÿ_mpc`` (Euler) and the canonical system.

    :attr:`info` reports the solver statistics (failures, statuses, the
    largest ``|σ|`` per order and DoF, solve times) and
    ``hard_limit_breaches``: the number of control cycles whose plant state
    ``(y, ẏ, ÿ)`` left the hard limits, per order and for any order.  It is 0
    whenever the QP enforces the limits at the executed point (deviation 5 of
    docs/method.md §7); the PD tail after ``s >= 1`` (deviation 3) is
    counted as well.

    Parameters
    ----------
    limits : mapping or KinematicLimits, optional
        ``{"position": (lo, hi), "velocity": ..., "acceleration": ..., "slack": (σp, σv, σa)}``;
        unlimited when omitted.
    lookahead : float
        Via-point activation time ahead of its phase [s] (1.0, docs/method.md §7).
    plant_gains : (float, float)
        ``K_p, K_d`` of the plant (300, 60).
    d1, d2, k2 : float
        Canonical system gains (30, 100, 2000).
    on_failure : {"raise", "record"}
        Raise :class:`MPCFailure`, or count the failure and keep the last plan.
    reference_params : dict, optional
        Keywords of the reference generator.
    **mpc_settings : Any
        Overrides of :class:`MPCSettings` fields.
    """

    capabilities = frozenset({"online_goal", "via_points", "kinematic_limits"})
    requires: ClassVar[frozenset[str]] = frozenset({"kinematic_limits"})
    stopping = StoppingRule(extra_time=0.0)
    #: The reference generator's kernels: the movement primitive that generalizes.
    #: The MPC's own plan keeps the paper's 30 truncated kernels (``MPCSettings.n_kernels``,
    #: docs/method-scenarios.md §5).
    basis_parameter = "reference_params.n_kernels"

    def __init__(
        self,
        limits: Mapping[str, Any] | KinematicLimits | None = None,
        lookahead: float = 1.0,
        plant_gains: tuple[float, float] = (300.0, 60.0),
        d1: float = 30.0,
        d2: float = 100.0,
        k2: float = 2000.0,
        on_failure: str = "raise",
        reference_params: Mapping[str, Any] | None = None,
        **mpc_settings: Any,
    ) -> None:
        super().__init__()
        if on_failure not in ("raise", "record"):
            raise ValueError(f"on_failure must be 'raise' or 'record', got {on_failure!r}")
        unknown = set(mpc_settings) - set(MPCSettings.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown MPC settings {sorted(unknown)}")
        KinematicLimits.check_spec(limits)
        self.limits = limits
        self.lookahead = float(lookahead)
        self.plant_gains = plant_gains
        self.Kp, self.Kd = spring_damper(*(float(g) for g in plant_gains))
        self._h_max = euler_step_bound(self.Kp, self.Kd)
        self.mpc_settings = dict(mpc_settings)
        self.settings = MPCSettings(**mpc_settings)
        self.on_failure = on_failure
        self.d1, self.d2, self.k2 = self._gains = canonical_gains(d1, d2, k2)
        self.reference_params = reference_params
        self.reference_generator = self.make_reference(dict(reference_params or {}))

    def make_reference(self, params: dict[str, Any]) -> ReferenceGenerator:
        """The reference generator behind the MPC, built from ``reference_params``.

        The extension point: any object with the :class:`ReferenceGenerator`
        methods works; subclass :class:`LimitedVariant` (give it a ``name``) and
        override this to put another movement generator under the same limits.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement make_reference")

    @property
    def basis_size(self) -> int | None:
        """The reference generator's kernels per DoF (its default unless given)."""
        given = super().basis_size
        return given if given is not None else getattr(self.reference_generator, "n_kernels", None)

    @property
    def info(self) -> dict[str, Any]:
        """Solver statistics of the running execution (for ``CellResult.info``)."""
        times = np.asarray(self._solve_times) if getattr(self, "_solve_times", None) else None
        out: dict[str, Any] = {
            "solver_failures": int(getattr(self, "_failures", 0)),
            "solver_statuses": dict(getattr(self, "_statuses", {})),
            "max_slack": getattr(self, "_max_slack", np.zeros(0)).tolist(),
            "horizon_points": int(self.mpc.horizon) if hasattr(self, "mpc") else 0,
            "hard_limit_breaches": dict(
                zip(
                    ("pos", "vel", "acc", "any"),
                    getattr(self, "_breaches", np.zeros(4, dtype=int)).tolist(),
                    strict=True,
                )
            ),
        }
        if times is not None:
            out["solve_time_median_s"] = float(np.median(times))
            out["solve_time_p99_s"] = float(np.percentile(times, 99))
            out["solver_iterations_median"] = float(np.median(self._iterations))
        return out

    # ---------------------------------------------------------------- hooks
    def _fit(self, demo: Demo) -> None:
        self.reference_generator.fit(demo)

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        n = y0.shape[0]
        self.limits_ = KinematicLimits.from_spec(self.limits, n)
        if np.any(y0 < self.limits_.hard_lower[0]) or np.any(y0 > self.limits_.hard_upper[0]):
            raise ValueError(f"start {y0} lies outside the hard position limits")
        self._check_goal(goal)
        self.reference_generator.start(y0, goal, duration)
        self._phase = CanonicalSystem(*self._gains)
        self._phase.reset(duration)
        self.mpc = mpc = KinematicLimitsMPC(n, self.limits_, 1.0 / duration, self.settings)
        mpc.goal = goal.copy()
        self._vias: dict[str, list[_Via]] = {}
        self._via_key: tuple[int, ...] | None = None  # the active via-points of _via_rows
        self._via_rows = mpc.via_array([])
        self._x = np.zeros((3, n))  # plant state: rows y, ẏ, ÿ
        self._x[0] = y0
        self._hz = np.empty((3, mpc.horizon + 1))  # horizon phases, then the executed point
        self._t = 0.0
        self._w: FloatArray | None = None
        self._rows = np.zeros((3, mpc.N))  # the plan's time regressors at the new phase
        self._goal_cmd = np.zeros((3, n))  # the command (g, 0, 0) once s >= 1
        self._goal_cmd[0] = goal
        self._cmd = np.zeros((3, n))  # the plan's command (y, ẏ, ÿ)_mpc
        self._solve_times: list[float] = []
        self._iterations: list[int] = []
        self._failures = 0
        self._statuses: dict[str, int] = {}
        self._max_slack = np.zeros((3, n))
        # cycles outside the hard box: pos, vel, acc, any
        self._breaches = np.zeros(4, dtype=np.int64)
        self._hard = np.stack([self.limits_.hard_lower, self.limits_.hard_upper])
        self._warm_up()
        return State(0.0, 0.0, y0.copy(), self._x[1].copy(), self._x[2].copy())

    def _warm_up(self) -> None:
        """The compiled cycle's and the phase search's machine code, and a first QP data
        preparation on copies, so that no :meth:`step` compiles."""
        warm(mpc_qp, phase_search)
        mpc = self.mpc
        predict_phases(self._phase.x, mpc.horizon_dt, mpc.horizon_dt, self._hz)
        ref = np.zeros((mpc.horizon, mpc.n))
        mpc.prepare(self._hz, ref, ref, self._x, self._via_rows, 0.0, True)

    def _check_goal(self, goal: FloatArray) -> None:
        lim = self.limits_
        if np.any(goal < lim.hard_lower[0]) or np.any(goal > lim.hard_upper[0]):
            raise ValueError(
                f"goal {goal} lies outside the hard position limits "
                f"[{lim.hard_lower[0]}, {lim.hard_upper[0]}]: the MPC is infeasible"
            )

    def _search(self, points: FloatArray) -> FloatArray:
        """Forward sequential nearest-point phase search on the reference (60 samples)."""
        sdot_d = self._phase.sdot_d
        return search_phases(
            lambda grid: self.reference_generator.reference(grid, np.full(grid.size, sdot_d))[0],
            points,
            self._phase.s,
            60,
        )

    def _apply_changes(self, changes: Changes) -> None:
        ref = self.reference_generator
        if changes.goal is not None:
            self._check_goal(changes.goal)
            ref.set_goal(changes.goal)
            self.mpc.goal = changes.goal.copy()
            self._goal_cmd[0] = changes.goal
        for name in changes.removed:
            for j, v in enumerate(self._vias.pop(name, [])):
                if v.active:
                    ref.remove_via_point(f"{name}#{j}")
        for name, (pts, phases) in changes.added.items():
            ph = self._search(pts) if phases is None else phases
            self._vias[name] = [_Via(float(s), y.copy()) for s, y in zip(ph, pts, strict=True)]
        self._via_key = None  # the via-point objects changed

    def _active_vias(self, s: float) -> FloatArray:
        """Activate the via-points due at phase ``s``; the QP's rows of those with ``s_v >= s``."""
        ahead = self.lookahead * self._phase.sdot_d
        ref = self.reference_generator
        active: list[_Via] = []
        for name, vias in self._vias.items():
            for j, v in enumerate(vias):
                if not v.active and v.s - ahead <= s <= v.s:
                    ref.add_via_point(f"{name}#{j}", v.s, v.y)
                    v.active = True
                if v.active and v.s >= s:
                    active.append(v)
        key = tuple(map(id, active))  # the objects live in self._vias until _apply_changes
        if key != self._via_key:
            self._via_key = key
            self._via_rows = self.mpc.via_array([(v.s, v.y) for v in active])
        return self._via_rows

    def _step(self, dt: float, changes: Changes) -> State:
        if dt > self._h_max:  # refused before any change is applied (the step is atomic)
            raise ValueError(
                f"{self.name}: dt = {dt:.4g} s is outside the stable range "
                f"(0, {self._h_max:.4g}] s of the plant's Euler step (gains {self.Kp:g}, "
                f"{self.Kd:g}); the MPC re-plans once per step, so call step() with a "
                "shorter control period"
            )
        if changes:
            self._apply_changes(changes)
        phase = self._phase.x
        s, sd, sdd = float(phase[0]), float(phase[1]), float(phase[2])
        via = self._active_vias(s)
        self.reference_generator.update(dt)
        if s < 1.0:
            self._plan(s, sd, sdd, via, dt)
        # the plant: the plan's command at the current phase (the rows of the QP's current
        # state), Euler, the phase, the command at the new phase (final state once s >= 1)
        mpc, x = self.mpc, self._x
        cmd = (
            self._goal_cmd if s >= 1.0 else mpc.command(self._plan_w(), mpc.current_rows, self._cmd)
        )
        if plant_euler(x, cmd, phase, dt, self.Kp, self.Kd, mpc.basis.centers, mpc.basis_scalars,
                       self._rows):  # fmt: skip
            cmd = mpc.command(self._plan_w(), self._rows, self._cmd)
        else:
            cmd = self._goal_cmd
        plant_finish(x, cmd, self.Kp, self.Kd, self._hard, self._breaches)
        self._t += dt
        return State(self._t, float(phase[0]), x[0].copy(), x[1].copy(), x[2].copy())

    def _plan_w(self) -> FloatArray:
        """The plan in force (there is one whenever ``s < 1``: the first cycle plans or raises)."""
        assert self._w is not None
        return self._w

    def _plan(self, s: float, sd: float, sdd: float, via: FloatArray, dt: float) -> None:
        """Re-solve the MPC from the plant's state at ``(s, ṡ, s̈)``; keep the plan if it fails.

        The horizon phases and the executed point come from the compiled
        :func:`~dmpbench.variants.compiled.mpc_qp.predict_phases`, the QP's data from
        :meth:`~.mpc.KinematicLimitsMPC.prepare`.
        """
        mpc, hz = self.mpc, self._hz
        H = mpc.horizon
        predict_phases(self._phase.x, mpc.horizon_dt, dt, hz)
        pos, vel = self.reference_generator.reference(hz[0, :H].copy(), hz[1, :H].copy())
        mpc.prepare(hz, pos, vel, self._x, via, sd * dt, True)
        sol = mpc.solve_prepared()
        self._solve_times.append(sol.solve_time)
        self._iterations.append(sol.iterations)
        self._statuses[sol.status] = self._statuses.get(sol.status, 0) + 1
        if sol.ok:
            self._w = sol.w
            np.maximum(self._max_slack, np.abs(sol.slack), out=self._max_slack)
            return
        self._failures += 1
        if self.on_failure == "raise" or self._w is None:
            raise MPCFailure(
                f"{self.name}: kinematic-limits MPC failed at t = {self._t:.4g} s "
                f"(s = {s:.4g}): OSQP status '{sol.status}' -- limits infeasible?",
                sol.status,
                self._t,
            )


class MPCDMPPlusPlus(LimitedVariant):
    """DMP++ feeding the kinematic-limits MPC (paper Fig. 5, blue curve of Fig. 6)."""

    name = "mpc_dmp_pp"
    label = "DMP++ + MPC"

    def make_reference(self, params: dict[str, Any]) -> ReferenceGenerator:
        return DMPPlusPlusReference(**params)


class MPCClassical(LimitedVariant):
    """GMP with classical scaling feeding the kinematic-limits MPC (mustard curve of Fig. 6)."""

    name = "mpc_classical"
    label = "DMP (classical scaling) + MPC"

    def make_reference(self, params: dict[str, Any]) -> ReferenceGenerator:
        return ClassicalScalingReference(**params)
