"""The registered shape metrics of a cell with respect to its demo (M1-M8, L1).

Position part in pose cells; see the conventions of :mod:`dmpbench.metrics.builtin`.
"""

from __future__ import annotations

import numpy as np

from ...scenarios.scenario import CellResult
from .. import shape
from ..registry import Direction, NotApplicable, metric
from .cell_view import aligned, cell_run, dof_labels, per_dof, reference_derivatives


@metric("rmse_demo", "L1: RMSE to the demo on normalized time, per DoF and norm", "m")
def rmse_demo(cell: CellResult) -> dict[str, float]:
    """``sqrt(mean_q ||y(u_q T_f) − y_d(u_q T_d)||²)`` (pose cells: position part, ``x, y, z``)."""
    a = aligned(cell)
    per, norm = shape.rms_difference(a.y, a.yd)
    return {"norm": norm, **per_dof(per)}


@metric(
    "shape_error",
    "M3: RMS of the difference of residuals about the endpoint lines, per DoF and norm",
    "m",
)
def shape_error(cell: CellResult) -> dict[str, float]:
    """``E_shape = RMS_q ||r(u_q) − r_d(u_q)||``, lines through (y_0, g) and (y_d0, g_d).

    Pose cells: position part (rows ``x, y, z``); quaternion components have no
    meaningful straight-line residual.
    """
    a = aligned(cell)
    run = cell_run(cell)
    r = shape.endpoint_residual(a.u, a.y, run.y0, run.goal)
    rd = shape.endpoint_residual(a.u, a.yd, run.demo.y0, run.demo.goal)
    per, norm = shape.rms_difference(r, rd)
    return {"norm": norm, **per_dof(per)}


@metric(
    "amplitude_ratio",
    "M4: range ratio to the demo per DoF and overscaling O = max||y-y0|| / max||yd-yd0||",
    "1",
    better="one",
)
def amplitude_ratio(cell: CellResult) -> dict[str, float]:
    """``A_i`` per DoF and ``O`` (whole run); pose cells: position part (``x, y, z``)."""
    run = cell_run(cell)
    out = per_dof(shape.amplitude_ratio(run.y, run.demo.y))
    out["overscaling"] = shape.overscaling(run.y, run.demo.y)
    return out


@metric(
    "mirroring",
    "M5: sign(int (y-y0) du) * sign(int (yd-yd0) du) and correlation of endpoint "
    "residuals; aggregates are the minimum over DoFs (-1 / negative: mirrored)",
    "1",
    better="higher",
)
def mirroring(cell: CellResult) -> dict[str, float]:
    """Sign indicator and residual correlation, per DoF and worst DoF.

    Pose cells: position part (rows ``x, y, z``).
    """
    a = aligned(cell)
    run = cell_run(cell)
    sign = shape.mirroring_sign(a.u, a.y, a.yd)
    r = shape.endpoint_residual(a.u, a.y, run.y0, run.goal)
    rd = shape.endpoint_residual(a.u, a.yd, run.demo.y0, run.demo.goal)
    corr = shape.correlation(r, rd)
    out = {"sign": float(np.min(sign))}
    out["corr"] = float(np.nanmin(corr)) if np.any(np.isfinite(corr)) else float("nan")
    labels = dof_labels(len(sign))
    for lab, sv, cv in zip(labels, sign, corr, strict=True):
        out[f"sign.{lab}"] = float(sv)
        out[f"corr.{lab}"] = float(cv)
    return out


@metric("motion_extent", "M6: max ||y - y0|| over the run (0: no motion)", "m", better="neutral")
def motion_extent(cell: CellResult) -> float:
    """``max_t ||y(t) − y_0||`` (the no-motion indicator when ``g = y_0``)."""
    return shape.motion_extent(cell_run(cell).y)


#: The absolute peaks beside a peak ratio only describe the run.
_PEAKS_NEUTRAL: dict[str, Direction] = {
    "peak": "neutral",
    "demo_peak": "neutral",
    "commanded_peak": "neutral",
}


def _peak_ratio(cell: CellResult, order: int) -> dict[str, float]:
    """Peak of the executed positions' derivative of ``order``, and of the reported one.

    ``ratio``/``peak`` come from the positions (docs/method-metrics.md §1.8);
    ``commanded_ratio``/``commanded_peak`` from the reported ``dy``/``ddy`` (what the
    paper's figures plot).
    """
    run = cell_run(cell)
    dyd, ddyd = reference_derivatives(cell)
    executed = run.v if order == 1 else run.a
    reported = run.dy if order == 1 else run.ddy
    dem = dyd if order == 1 else ddyd
    demo_peak = shape.peak_norm(dem) * (run.demo.duration / run.T_f) ** order
    out: dict[str, float] = {}
    for prefix, gen in (("", executed), ("commanded_", reported)):
        peak = shape.peak_norm(gen)
        out[f"{prefix}ratio"] = peak / demo_peak if demo_peak > 0 else float("nan")
        out[f"{prefix}peak"] = peak
    out["demo_peak"] = demo_peak
    return {k: out[k] for k in ("ratio", "peak", "demo_peak", "commanded_ratio", "commanded_peak")}


@metric(
    "peak_velocity_ratio",
    "M7: max||v|| of the executed positions over the run, relative to the demo's "
    "max||dyd|| * T_d/T_f; commanded_*: the same from the reported dy",
    "1 (peaks in m/s)",
    better="one",
    sub_better=_PEAKS_NEUTRAL,
    sub_units={"ratio": "1", "peak": "m/s", "demo_peak": "m/s"},
)
def peak_velocity_ratio(cell: CellResult) -> dict[str, float]:
    """``v_max / (max||ẏ_d|| T_d/T_f)``, ``v`` = central difference of the positions."""
    return _peak_ratio(cell, 1)


@metric(
    "peak_acceleration_ratio",
    "M7: max||a|| of the executed positions over the run, relative to the demo's "
    "max||ddyd|| * (T_d/T_f)^2; commanded_*: the same from the reported ddy",
    "1 (peaks in m/s^2)",
    better="one",
    sub_better=_PEAKS_NEUTRAL,
    sub_units={"ratio": "1", "peak": "m/s²", "demo_peak": "m/s²"},
)
def peak_acceleration_ratio(cell: CellResult) -> dict[str, float]:
    """``a_max / (max||ÿ_d|| (T_d/T_f)²)``, ``a`` = second central difference of the positions."""
    return _peak_ratio(cell, 2)


@metric(
    "acceleration_profile_error",
    "M1 E_acc: normalized-time acceleration profile distance to the demo (0: same profile); "
    "executed positions' acceleration",
    "1",
)
def acceleration_profile_error(cell: CellResult) -> float:
    """``E_acc`` (eq. 11a's quantity)."""
    a = aligned(cell)
    return shape.profile_error(a.ddy, a.ddyd)


@metric(
    "velocity_profile_error",
    "M2 E_vel: normalized-time velocity profile distance to the demo (0: same profile); "
    "executed positions' velocity",
    "1",
)
def velocity_profile_error(cell: CellResult) -> float:
    """``E_vel``."""
    a = aligned(cell)
    return shape.profile_error(a.dy, a.dyd)


@metric("path_length_ratio", "M8: path length L / L_demo (whole run)", "1", better="one")
def path_length_ratio(cell: CellResult) -> float:
    """``L / L_demo`` with ``L = Σ ||y_{k+1} − y_k||``."""
    run = cell_run(cell)
    ld = shape.path_length(run.demo.y)
    if ld == 0:
        raise NotApplicable("the demo does not move")
    return shape.path_length(run.y) / ld
