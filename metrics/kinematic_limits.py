"""Kinematic-limit metrics of Fig. 6 (docs/method-metrics.md §1.6, M14).

Limits come from ``scenario.extras["limits"]`` (``{"position": (lo, hi),
"velocity": ..., "acceleration": ..., "slack": (σp, σv, σa)}``), hard limits
being the soft ones widened by the slack bounds.  Velocities and accelerations
are those of the executed positions ``y`` (central differences on de-duplicated
time stamps, docs/method-metrics.md §1.8); the sub-rows ``commanded.*`` repeat
each metric on the reported ``dy``, ``ddy`` (the MPC's state, what Fig. 6
plots).  The per-sample excess is the largest over the DoFs.  Every metric is
reported per order (``pos``, ``vel``, ``acc``) plus an overall entry; cells
of scenarios without limits are :class:`~metrics.registry.NotApplicable`.

The solver statistics (maximum slack, solver failures, hard-limit breaches
per control cycle) are read from ``cell.info`` as recorded by the limits MPC
(:class:`dmpbench.variants.kinematic_limits.variants.LimitedVariant`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..scenarios.scenario import CellResult
from ..variants.kinematic_limits.variants import ORDERS, KinematicLimits
from .kinematics import executed_derivatives
from .registry import NotApplicable, metric

_SHORT = {"position": "pos", "velocity": "vel", "acceleration": "acc"}


def _signals(
    cell: CellResult, commanded: bool = False
) -> tuple[np.ndarray, list[np.ndarray], KinematicLimits]:
    """Times, ``[y, v, a]`` and the limits; ``commanded``: the reported ``dy``, ``ddy``."""
    spec = cell.scenario.extras.get("limits")
    if spec is None:
        raise NotApplicable("the scenario defines no kinematic limits (extras['limits'])")
    tr = cell.trajectory
    assert tr is not None
    keep = np.concatenate([[True], np.diff(tr.t) > 0])
    lim = KinematicLimits.from_spec(spec, tr.y.shape[1])
    t, y = tr.t[keep], tr.y[keep]
    if commanded:
        return t, [y, tr.dy[keep], tr.ddy[keep]], lim
    if t.size < 2:
        raise NotApplicable("trajectory has fewer than 2 distinct samples")
    v, a = executed_derivatives(t, y)
    return t, [y, v, a], lim


def _both(fn: Callable[[CellResult, bool], dict[str, float]], cell: CellResult) -> dict[str, float]:
    """``fn`` on the executed signals, then on the reported ones as ``commanded.<row>``."""
    out = fn(cell, False)
    out.update({f"commanded.{k}": v for k, v in fn(cell, True).items()})
    return out


def _excess(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``max(0, x - hi, lo - x)`` per sample, maximised over DoFs."""
    return np.max(np.maximum(0.0, np.maximum(x - hi, lo - x)), axis=1)


def _violation(cell: CellResult, hard: bool, commanded: bool) -> dict[str, float]:
    _, xs, lim = _signals(cell, commanded)
    lo = lim.hard_lower if hard else lim.lower
    hi = lim.hard_upper if hard else lim.upper
    out = {
        _SHORT[o]: float(np.max(_excess(x, lo[i], hi[i])))
        for i, (o, x) in enumerate(zip(ORDERS, xs, strict=True))
    }
    out["max"] = max(out.values())
    return out


#: Units of the per-order rows (``max``: the largest excess over all orders, in the
#: limits' own units, so mixed).
_PER_ORDER = {"pos": "m", "vel": "m/s", "acc": "m/s²", "max": "m, m/s or m/s²"}
_PER_ORDER_INTEGRATED = {"pos": "m·s", "vel": "m", "acc": "m/s", "max": "m·s, m or m/s"}


@metric(
    "limit_violation_soft",
    "M14: largest excess over the soft limits, per order (pos/vel/acc) and overall (max); "
    "commanded.*: on the reported dy, ddy",
    "m, m/s, m/s²",
    sub_units=_PER_ORDER,
)
def limit_violation_soft(cell: CellResult) -> dict[str, float]:
    """``V_o^soft = max_t max(0, x_o - ub_o, lb_o - x_o)``."""
    return _both(lambda c, cmd: _violation(c, hard=False, commanded=cmd), cell)


@metric(
    "limit_violation_hard",
    "M14: largest excess over the hard limits (soft ± slack bound); commanded.*: on the "
    "reported dy, ddy (0 for a feasible MPC run)",
    "m, m/s, m/s²",
    sub_units=_PER_ORDER,
)
def limit_violation_hard(cell: CellResult) -> dict[str, float]:
    """``V_o^hard``: as the soft violation with the hard limits."""
    return _both(lambda c, cmd: _violation(c, hard=True, commanded=cmd), cell)


@metric(
    "time_outside_soft_limits",
    "M14: fraction of the run outside the soft limits, per order and for any order; "
    "commanded.*: on the reported dy, ddy",
    "1",
)
def time_outside_soft_limits(cell: CellResult) -> dict[str, float]:
    """``F_o = (1/t_end) ∫ 1[x_o ∉ [lb_o, ub_o]] dt`` (left Riemann sum on the samples)."""
    return _both(_time_outside, cell)


def _time_outside(cell: CellResult, commanded: bool) -> dict[str, float]:
    t, xs, lim = _signals(cell, commanded)
    dt = np.diff(t)
    span = float(t[-1] - t[0])
    if span <= 0:
        raise NotApplicable("trajectory has a single time stamp")
    flags = [_excess(x, lim.lower[i], lim.upper[i])[:-1] > 0 for i, x in enumerate(xs)]
    out = {_SHORT[o]: float(np.sum(dt * f) / span) for o, f in zip(ORDERS, flags, strict=True)}
    out["any"] = float(np.sum(dt * np.logical_or.reduce(flags)) / span)
    return out


@metric(
    "limit_violation_integrated",
    "M14: time integral of the excess over the soft limits, per order (pos/vel/acc) and max; "
    "commanded.*: on the reported dy, ddy",
    "m·s, m, m/s",
    sub_units=_PER_ORDER_INTEGRATED,
)
def limit_violation_integrated(cell: CellResult) -> dict[str, float]:
    """``I_o = ∫ max(0, x_o - ub_o, lb_o - x_o) dt`` (trapezoidal rule on the samples)."""
    return _both(_integrated, cell)


def _integrated(cell: CellResult, commanded: bool) -> dict[str, float]:
    t, xs, lim = _signals(cell, commanded)
    out = {
        _SHORT[o]: float(np.trapezoid(_excess(x, lim.lower[i], lim.upper[i]), t))
        for i, (o, x) in enumerate(zip(ORDERS, xs, strict=True))
    }
    out["max"] = max(out.values())
    return out


def _info(cell: CellResult, key: str) -> Any:
    if cell.scenario.extras.get("limits") is None:
        raise NotApplicable("the scenario defines no kinematic limits")
    if key not in cell.info:
        raise NotApplicable(f"no '{key}' recorded for this cell (cell.info)")
    return cell.info[key]


@metric(
    "max_slack",
    "M14: largest |slack| of the MPC solutions, per order (pos/vel/acc) and max; "
    "at most the slack bound",
    "m, m/s, m/s²",
    sub_units=_PER_ORDER,
)
def max_slack(cell: CellResult) -> dict[str, float]:
    """``max_t |σ_o(t)|`` over the DoFs (``cell.info["max_slack"]``, shape (3, n))."""
    slack = np.abs(np.asarray(_info(cell, "max_slack"), dtype=float))
    if slack.size == 0:
        raise NotApplicable("the MPC was never solved in this cell")
    per = slack.reshape(3, -1).max(axis=1)
    out = {_SHORT[o]: float(v) for o, v in zip(ORDERS, per, strict=True)}
    out["max"] = max(out.values())
    return out


@metric(
    "hard_limit_breaches",
    "M14: control cycles whose plant state left the hard limits, per order and for any order; "
    "0 for a sound MPC",
    "1",
)
def hard_limit_breaches(cell: CellResult) -> dict[str, float]:
    """Cycle counts ``info["hard_limit_breaches"]`` (keys ``pos``, ``vel``, ``acc``, ``any``)."""
    counts = _info(cell, "hard_limit_breaches")
    return {k: float(counts[k]) for k in ("pos", "vel", "acc", "any")}


@metric("solver_failures", "M14: number of MPC solver failures recorded for the run", "1")
def solver_failures(cell: CellResult) -> float:
    """Failures counted by the limits MPC (``cell.info["solver_failures"]``)."""
    return float(_info(cell, "solver_failures"))
