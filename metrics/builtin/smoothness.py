"""The registered smoothness metrics of a cell: jumps at events and jerk (M11-M13).

Every one is computed from the executed positions (their central differences,
docs/method-metrics.md §1.8), not from the reported ``dy``/``ddy``.  Position part
in pose cells; see the conventions of :mod:`dmpbench.metrics.builtin`.
"""

from __future__ import annotations

import numpy as np

from ...scenarios.scenario import CellResult
from .. import kinematics, shape, smoothness
from ..registry import NotApplicable, metric
from .cell_view import CellRun, cell_run


def _event_times(cell: CellResult, run: CellRun) -> list[float]:
    dt = cell.scenario.dt
    times = sorted({float(e.t) for e in cell.scenario.events if e.t > 0.5 * dt})
    times = [te for te in times if te <= run.t[-1]]
    if not times:
        raise NotApplicable("no event after the start of the run")
    return times


def _jumps(cell: CellResult, order: int) -> dict[str, float]:
    run = cell_run(cell)
    times = _event_times(cell, run)
    dt = cell.scenario.dt
    x = run.a if order == 2 else run.v
    per, typical = smoothness.jumps_at_events(run.t, x, times, dt)
    scale = 1.0 if order == 2 else 1.0 / dt
    worst = float(np.nanmax(per)) if np.any(np.isfinite(per)) else float("nan")
    out = {
        "max": worst * scale,
        "typical": typical * scale,
        "ratio": smoothness.jump_ratio(worst, typical),
    }
    for te, v in zip(times, per, strict=True):
        out[f"at_{te:g}s"] = float(v) * scale
    return out


@metric(
    "acceleration_jump",
    "M11: max ||a_{k+1} - a_k|| (executed positions) within 2 dt of each event, max over "
    "events, typical (median) step and their ratio",
    "m/s^2 (ratio 1)",
    sub_better={"typical": "neutral"},
    sub_units={"ratio": "1", "max": "m/s²", "typical": "m/s²"},
)
def acceleration_jump(cell: CellResult) -> dict[str, float]:
    """``Δa_e`` per event, ``max``, ``typical`` and ``ratio = max / typical``.

    Events are the scenario's event times after the start (``t_e > dt/2``);
    set-up events at ``t = 0`` have no "before" and are skipped.
    """
    return _jumps(cell, 2)


@metric(
    "velocity_jump",
    "M13: max ||v_{k+1} - v_k|| / dt (executed positions) within 2 dt of each event, "
    "typical step and ratio",
    "m/s^2 (ratio 1)",
    sub_better={"typical": "neutral"},
    sub_units={"ratio": "1", "max": "m/s²", "typical": "m/s²"},
)
def velocity_jump(cell: CellResult) -> dict[str, float]:
    """Velocity continuity at events: should equal the acceleration magnitude."""
    return _jumps(cell, 1)


@metric(
    "jerk",
    "M12: integrated squared jerk, LDLJ (higher is smoother) and peak jerk over the run, "
    "from the third difference of the executed positions",
    "m^2/s^5, 1, m/s^3",
    sub_better={"ldlj": "higher"},
    sub_units={"integrated": "m²/s⁵", "ldlj": "1", "peak": "m/s³"},
)
def jerk(cell: CellResult) -> dict[str, float]:
    """``J = ∫||j||² dt``, ``LDLJ`` and ``max||j||`` with ``j = D a = D³ y`` (positions)."""
    run = cell_run(cell)
    j = smoothness.jerk_profile(run.t, run.a)
    J = smoothness.integrated_squared_jerk(run.t, j)
    duration = float(run.t[-1] - run.t[0])
    speed = shape.peak_norm(run.v)
    # positions moving slower than the floor (a frozen run's rounding noise): no motion
    speed = speed if speed >= kinematics.SCALE_FLOOR else 0.0
    return {
        "integrated": J,
        "ldlj": smoothness.log_dimensionless_jerk(duration, speed, J),
        "peak": shape.peak_norm(j),
    }
