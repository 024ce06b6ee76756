"""The registered metrics: thin wrappers mapping a cell to the array functions.

Conventions (docs/method-metrics.md §0; shared by every metric below)

* Samples.  Repeated time stamps are dropped first (the first sample of a stamp
  is kept).  Time is measured from the first logged sample.
* Derivatives.  Executions use their *logged* ``dy`` and ``ddy`` (for variants
  run kinematically, e.g. VMP, these are the reference's); the demo uses
  central differences of its positions (one-sided at the ends), the same for
  every demo whatever derivatives the scenario loaded for training.  The jerk
  is the central difference of the logged acceleration.
* Alignment.  Point-by-point comparisons with the demo use normalized time
  ``u = t / T`` (``T = T_f`` for the execution, ``T_d`` for the demo) on
  ``Q = 500`` points (300 for DTW and Fréchet, whose cost is O(Q²), and for
  SEA; 50 for their ``_coarse`` versions used by large sweeps); derivatives
  are rescaled by ``T`` (velocity) and ``T²`` (acceleration).  The convergence
  tail after ``T_f`` is excluded there.
  Extremum-based metrics (amplitude, overscaling, extent, peaks), reaching,
  jerk and path length use the whole run, tail included.
* Goal.  ``g`` is the final (possibly displaced) goal of the scenario.
* Names.  Per-DoF sub-metrics are labelled ``x, y, z`` (``q1..qn`` beyond 3
  DoFs); ``norm`` aggregates with the Euclidean norm over DoFs.
* Pose cells.  In cells whose scenario requires the ``orientation``
  capability, ``y`` is the pose ``[x, y, z, q_w, q_x, q_y, q_z]``
  (:mod:`dmpbench.variants.pose`).  Every metric below then uses the **position part**
  (columns :data:`POSITION`, of the execution, the demo, the goal, the start and
  the via-points), so values are in metres as labelled and per-DoF rows are
  ``x, y, z``.  Orientation counterparts (degrees, rad/s) are in
  :mod:`dmpbench.metrics.pose`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..scenarios.scenario import CellResult
from ..variants.base import Demo, FloatArray
from ..variants.pose import POSE_DIM
from . import reaching, shape, similarity, smoothness, timing, viapoints
from .alignment import DEFAULT_GRID, central_difference, covers, dedupe, normalized_grid
from .alignment import resample_normalized as _resample
from .registry import Direction, NotApplicable, metric

#: Grid size for the O(Q²) curve distances and SEA.
SIMILARITY_GRID = 300
#: Grid size of the coarse curve distances ``dtw_coarse`` and ``frechet_coarse``, for
#: sweeps of thousands of cells (e.g. the ``lasa`` suite) where the 300-point ones
#: (~55 ms each per cell, pure-Python O(Q²) recursions) dominate the run time.
COARSE_GRID = 50
#: Position columns of a pose ``[x, y, z, q_w, q_x, q_y, q_z]`` (:mod:`dmpbench.variants.pose`).
POSITION = slice(0, 3)


def is_pose(cell: CellResult) -> bool:
    """True when the cell's scenario requires ``orientation`` (``y`` holds poses)."""
    return "orientation" in cell.scenario.capabilities


def compared_columns(cell: CellResult) -> slice:
    """The columns of ``y`` the built-in metrics compare.

    All of them, except in pose cells (:func:`is_pose`): the position part
    :data:`POSITION`.  ``NotApplicable`` for an orientation scenario whose
    samples are not 7-vector poses (no position part to measure in metres).
    """
    if not is_pose(cell):
        return slice(None)
    tr = cell.trajectory
    n = cell.demo.n_dof if tr is None else tr.y.shape[1]
    if n != POSE_DIM:
        raise NotApplicable(
            f"orientation scenario with {n}-column samples: no position part "
            f"(poses are {POSE_DIM}-vectors)"
        )
    return POSITION


def _demo_part(demo: Demo, cols: slice) -> Demo:
    if cols == slice(None):
        return demo
    return Demo(demo.t, demo.y[:, cols], demo.dy[:, cols], demo.ddy[:, cols])


def dof_labels(n: int) -> list[str]:
    """Sub-metric labels of the DoFs: ``x, y, z`` up to 3, else ``q1..qn``."""
    return ["x", "y", "z"][:n] if n <= 3 else [f"q{i + 1}" for i in range(n)]


def _per_dof(values: FloatArray) -> dict[str, float]:
    return {k: float(v) for k, v in zip(dof_labels(len(values)), values, strict=True)}


@dataclass(frozen=True)
class _Run:
    """The execution's samples, de-duplicated, with time from the first sample."""

    t: FloatArray
    s: FloatArray
    y: FloatArray
    dy: FloatArray
    ddy: FloatArray
    T_f: float
    goal: FloatArray
    y0: FloatArray
    demo: Demo
    cols: slice


def _run(cell: CellResult) -> _Run:
    """The compared columns (:func:`compared_columns`) of the run, goal, start and demo."""
    tr = cell.trajectory
    if tr is None:
        raise NotApplicable("no trajectory")
    cols = compared_columns(cell)
    t, s, y, dy, ddy = dedupe(tr.t, tr.s, tr.y[:, cols], tr.dy[:, cols], tr.ddy[:, cols])
    if t.size < 2:
        raise NotApplicable("trajectory has fewer than 2 distinct samples")
    return _Run(
        t=t - t[0],
        s=s,
        y=y,
        dy=dy,
        ddy=ddy,
        T_f=cell.scenario.commanded_duration(cell.demo),
        goal=cell.scenario.final_goal()[cols],
        y0=cell.scenario.start(cell.demo)[cols],
        demo=_demo_part(cell.demo, cols),
        cols=cols,
    )


def _demo_derivatives(d: Demo) -> tuple[FloatArray, FloatArray]:
    dy = central_difference(d.t, d.y)
    return dy, central_difference(d.t, dy)


@dataclass(frozen=True)
class _Aligned:
    """Execution and demo on one normalized-time grid (derivatives per unit u)."""

    u: FloatArray
    y: FloatArray
    dy: FloatArray
    ddy: FloatArray
    yd: FloatArray
    dyd: FloatArray
    ddyd: FloatArray


def _aligned(cell: CellResult, n_points: int = DEFAULT_GRID) -> _Aligned:
    run = _run(cell)
    if not covers(run.t, run.T_f):
        raise NotApplicable(f"trajectory ends at t={run.t[-1]:.4g} s, before T_f={run.T_f:.4g} s")
    d = run.demo
    dyd, ddyd = _demo_derivatives(d)
    T_f, T_d = run.T_f, d.duration
    return _Aligned(
        u=normalized_grid(n_points),
        y=_resample(run.t, run.y, T_f, n_points),
        dy=_resample(run.t, run.dy, T_f, n_points, order=1),
        ddy=_resample(run.t, run.ddy, T_f, n_points, order=2),
        yd=_resample(d.t, d.y, T_d, n_points),
        dyd=_resample(d.t, dyd, T_d, n_points, order=1),
        ddyd=_resample(d.t, ddyd, T_d, n_points, order=2),
    )


def _aligned_positions(cell: CellResult, n_points: int) -> tuple[FloatArray, FloatArray]:
    """Execution and demo positions only, on the grid of :func:`_aligned` (cheaper)."""
    run = _run(cell)
    if not covers(run.t, run.T_f):
        raise NotApplicable(f"trajectory ends at t={run.t[-1]:.4g} s, before T_f={run.T_f:.4g} s")
    d = run.demo
    return _resample(run.t, run.y, run.T_f, n_points), _resample(d.t, d.y, d.duration, n_points)


# --------------------------------------------------------------------------- #
# reaching (M10) and via-points (M9)
# --------------------------------------------------------------------------- #
@metric(
    "goal_error",
    "M10: final ||y-g||, ||dy||, ||ddy|| and reaching-time overrun t_reach - T_f",
    "m, m/s, m/s^2, s",
    sub_better={"reached": "higher"},
)
def goal_error(cell: CellResult) -> dict[str, float]:
    """Final errors and the overrun ``t_reach − T_f`` (NaN, ``reached = 0`` if never reached).

    Pose cells: position part only (``||p(t_end) − p_g||`` [m], ``||ṗ||``,
    ``||p̈||``; reaching by position); the orientation error is
    ``orientation_goal_error_deg`` (:mod:`dmpbench.metrics.pose`).
    """
    run = _run(cell)
    pos, vel, acc = reaching.final_errors(run.y, run.dy, run.ddy, run.goal)
    t_reach = reaching.reaching_time(run.t, run.y, run.dy, run.goal)
    return {
        "position": pos,
        "velocity": vel,
        "acceleration": acc,
        "overrun": t_reach - run.T_f,
        "reached": float(np.isfinite(t_reach)),
    }


def _with_assigned_phases(
    cell: CellResult, vias: list[viapoints.ViaPoint]
) -> list[viapoints.ViaPoint]:
    """Fill in the phases the variant assigned to via-points given without one.

    Read from ``cell.info["via_point_phases"]``, the runner's records
    ``{"t": t, "phases": {group: [s_1, ...]}}`` after each event step: a point
    takes its group's phase from the first record at or after its activation
    and before its deactivation.
    """
    records = cell.info.get("via_point_phases")
    if not isinstance(records, list):
        return vias
    out = []
    for via in vias:
        tol = 1e-9 * max(1.0, abs(via.t_on))
        phase = via.phase
        for rec in records if phase is None else ():
            try:
                t_rec = float(rec["t"])
                value = float(rec["phases"][via.group][via.index])
            except (KeyError, IndexError, TypeError, ValueError):
                continue
            if via.t_on - tol <= t_rec < via.t_off - tol:
                phase = value
                break
        out.append(via if phase == via.phase else replace(via, phase=phase))
    return out


def cell_via_point_errors(cell: CellResult) -> list[viapoints.ViaPointError]:
    """Errors of every scheduled via-point of ``cell`` (M9, :mod:`dmpbench.metrics.viapoints`).

    Distances are measured on the compared columns (:func:`compared_columns`:
    the position part in pose cells, in metres); the returned errors keep the
    whole via-point (``err.via.point`` is the full pose in pose cells), so
    orientation metrics can be evaluated at ``err.t_closest``.  Phases the
    variant assigned are filled in (:func:`_with_assigned_phases`).

    Raises
    ------
    NotApplicable
        When the scenario has no via-point events.
    """
    vias = viapoints.schedule(cell.scenario.events)
    if not vias:
        raise NotApplicable("scenario has no via-point events")
    vias = _with_assigned_phases(cell, vias)
    run = _run(cell)
    full = {(v.group, v.index, v.t_on): v for v in vias}
    parts = [replace(v, point=v.point[run.cols]) for v in vias]
    errs = viapoints.via_point_errors(run.t, run.y, parts, run.s)
    return [replace(e, via=full[e.via.group, e.via.index, e.via.t_on]) for e in errs]


@metric(
    "via_point_error",
    "M9: distance of each via-point active when reached to the executed path; "
    "max over them, count, pass (<= 1e-3 m), phase error when phases are explicit",
    "m",
    sub_better={"passed": "higher", "n_counted": "neutral", "n_skipped": "neutral"},
)
def via_point_error(cell: CellResult) -> dict[str, float]:
    """Path (and phase) errors of via-points reached while active (:mod:`.viapoints`).

    Pose cells: distances of the position part [m]; the orientation error at
    the closest approach is ``orientation_via_point_error_deg``
    (:mod:`dmpbench.metrics.pose`).
    """
    errs = cell_via_point_errors(cell)
    counted = [e for e in errs if e.counted]
    if not counted:
        raise NotApplicable("no via-point was reached while active")
    worst = max(e.distance for e in counted)
    out: dict[str, float] = {
        "max": worst,
        "n_counted": float(len(counted)),
        "n_skipped": float(len(errs) - len(counted)),
        "passed": float(worst <= viapoints.PASS_TOL),
    }
    phase = [e.phase_error for e in counted if e.phase_error is not None]
    if phase:
        out["phase_max"] = max(phase)
    for e in counted:
        key = f"{e.via.group}_{e.via.index}"
        if key in out:
            key = f"{key}@{e.via.t_on:g}s"
        out[key] = e.distance
    return out


# --------------------------------------------------------------------------- #
# shape with respect to the demo (M1-M7, L1)
# --------------------------------------------------------------------------- #
@metric("rmse_demo", "L1: RMSE to the demo on normalized time, per DoF and norm", "m")
def rmse_demo(cell: CellResult) -> dict[str, float]:
    """``sqrt(mean_q ||y(u_q T_f) − y_d(u_q T_d)||²)`` (pose cells: position part, ``x, y, z``)."""
    a = _aligned(cell)
    per, norm = shape.rms_difference(a.y, a.yd)
    return {"norm": norm, **_per_dof(per)}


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
    a = _aligned(cell)
    run = _run(cell)
    r = shape.endpoint_residual(a.u, a.y, run.y0, run.goal)
    rd = shape.endpoint_residual(a.u, a.yd, run.demo.y0, run.demo.goal)
    per, norm = shape.rms_difference(r, rd)
    return {"norm": norm, **_per_dof(per)}


@metric(
    "amplitude_ratio",
    "M4: range ratio to the demo per DoF and overscaling O = max||y-y0|| / max||yd-yd0||",
    "1",
    better="one",
)
def amplitude_ratio(cell: CellResult) -> dict[str, float]:
    """``A_i`` per DoF and ``O`` (whole run); pose cells: position part (``x, y, z``)."""
    run = _run(cell)
    out = _per_dof(shape.amplitude_ratio(run.y, run.demo.y))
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
    a = _aligned(cell)
    run = _run(cell)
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
    return shape.motion_extent(_run(cell).y)


#: The absolute peaks beside a peak ratio only describe the run.
_PEAKS_NEUTRAL: dict[str, Direction] = {"peak": "neutral", "demo_peak": "neutral"}


def _peak_ratio(cell: CellResult, order: int) -> dict[str, float]:
    run = _run(cell)
    dyd, ddyd = _demo_derivatives(run.demo)
    gen = run.dy if order == 1 else run.ddy
    dem = dyd if order == 1 else ddyd
    peak = shape.peak_norm(gen)
    demo_peak = shape.peak_norm(dem) * (run.demo.duration / run.T_f) ** order
    ratio = peak / demo_peak if demo_peak > 0 else float("nan")
    return {"ratio": ratio, "peak": peak, "demo_peak": demo_peak}


@metric(
    "peak_velocity_ratio",
    "M7: max||dy|| over the run, relative to the demo's max||dyd|| * T_d/T_f",
    "1 (peaks in m/s)",
    better="one",
    sub_better=_PEAKS_NEUTRAL,
)
def peak_velocity_ratio(cell: CellResult) -> dict[str, float]:
    """``v_max / (max||ẏ_d|| T_d/T_f)``."""
    return _peak_ratio(cell, 1)


@metric(
    "peak_acceleration_ratio",
    "M7: max||ddy|| over the run, relative to the demo's max||ddyd|| * (T_d/T_f)^2",
    "1 (peaks in m/s^2)",
    better="one",
    sub_better=_PEAKS_NEUTRAL,
)
def peak_acceleration_ratio(cell: CellResult) -> dict[str, float]:
    """``a_max / (max||ÿ_d|| (T_d/T_f)²)``."""
    return _peak_ratio(cell, 2)


@metric(
    "acceleration_profile_error",
    "M1 E_acc: normalized-time acceleration profile distance to the demo (0: same profile)",
    "1",
)
def acceleration_profile_error(cell: CellResult) -> float:
    """``E_acc`` (eq. 11a's quantity)."""
    a = _aligned(cell)
    return shape.profile_error(a.ddy, a.ddyd)


@metric(
    "velocity_profile_error",
    "M2 E_vel: normalized-time velocity profile distance to the demo (0: same profile)",
    "1",
)
def velocity_profile_error(cell: CellResult) -> float:
    """``E_vel``."""
    a = _aligned(cell)
    return shape.profile_error(a.dy, a.dyd)


@metric("path_length_ratio", "M8: path length L / L_demo (whole run)", "1", better="one")
def path_length_ratio(cell: CellResult) -> float:
    """``L / L_demo`` with ``L = Σ ||y_{k+1} − y_k||``."""
    run = _run(cell)
    ld = shape.path_length(run.demo.y)
    if ld == 0:
        raise NotApplicable("the demo does not move")
    return shape.path_length(run.y) / ld


# --------------------------------------------------------------------------- #
# smoothness (M11-M13)
# --------------------------------------------------------------------------- #
def _event_times(cell: CellResult, run: _Run) -> list[float]:
    dt = cell.scenario.dt
    times = sorted({float(e.t) for e in cell.scenario.events if e.t > 0.5 * dt})
    times = [te for te in times if te <= run.t[-1]]
    if not times:
        raise NotApplicable("no event after the start of the run")
    return times


def _jumps(cell: CellResult, order: int) -> dict[str, float]:
    run = _run(cell)
    times = _event_times(cell, run)
    dt = cell.scenario.dt
    x = run.ddy if order == 2 else run.dy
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
    "M11: max ||ddy_{k+1} - ddy_k|| within 2 dt of each event, max over events, "
    "typical (median) step and their ratio",
    "m/s^2 (ratio 1)",
    sub_better={"typical": "neutral"},
)
def acceleration_jump(cell: CellResult) -> dict[str, float]:
    """``Δa_e`` per event, ``max``, ``typical`` and ``ratio = max / typical``.

    Events are the scenario's event times after the start (``t_e > dt/2``);
    set-up events at ``t = 0`` have no "before" and are skipped.
    """
    return _jumps(cell, 2)


@metric(
    "velocity_jump",
    "M13: max ||dy_{k+1} - dy_k|| / dt within 2 dt of each event, typical step and ratio",
    "m/s^2 (ratio 1)",
    sub_better={"typical": "neutral"},
)
def velocity_jump(cell: CellResult) -> dict[str, float]:
    """Velocity continuity at events: should equal the acceleration magnitude."""
    return _jumps(cell, 1)


@metric(
    "jerk",
    "M12: integrated squared jerk, LDLJ (higher is smoother) and peak jerk over the run",
    "m^2/s^5, 1, m/s^3",
    sub_better={"ldlj": "higher"},
)
def jerk(cell: CellResult) -> dict[str, float]:
    """``J = ∫||j||² dt``, ``LDLJ`` and ``max||j||`` with ``j`` = d(logged ddy)/dt."""
    run = _run(cell)
    j = smoothness.jerk_profile(run.t, run.ddy)
    J = smoothness.integrated_squared_jerk(run.t, j)
    duration = float(run.t[-1] - run.t[0])
    return {
        "integrated": J,
        "ldlj": smoothness.log_dimensionless_jerk(duration, shape.peak_norm(run.dy), J),
        "peak": shape.peak_norm(j),
    }


# --------------------------------------------------------------------------- #
# curve similarity (L2-L4)
# --------------------------------------------------------------------------- #
@metric(
    "dtw",
    "L2: DTW distance to the demo divided by the warping-path length (both curves "
    f"resampled on {SIMILARITY_GRID} normalized-time points)",
    "m",
)
def dtw(cell: CellResult) -> float:
    """Average matched distance of the optimal warping."""
    a = _aligned(cell, SIMILARITY_GRID)
    return similarity.dtw(a.y, a.yd)[1]


@metric(
    "frechet",
    f"L3: discrete Fréchet distance to the demo ({SIMILARITY_GRID} normalized-time points)",
    "m",
)
def frechet(cell: CellResult) -> float:
    """Dog-leash distance; sensitive to overscaling."""
    a = _aligned(cell, SIMILARITY_GRID)
    return similarity.frechet(a.y, a.yd)


@metric(
    "dtw_coarse",
    f"L2 on a coarse grid for large sweeps: as dtw, on {COARSE_GRID} normalized-time points",
    "m",
)
def dtw_coarse(cell: CellResult) -> float:
    """:func:`dtw` at ``COARSE_GRID`` points (cost O(Q²), ~36x cheaper than 300)."""
    return similarity.dtw(*_aligned_positions(cell, COARSE_GRID))[1]


@metric(
    "frechet_coarse",
    f"L3 on a coarse grid for large sweeps: as frechet, on {COARSE_GRID} normalized-time points",
    "m",
)
def frechet_coarse(cell: CellResult) -> float:
    """:func:`frechet` at ``COARSE_GRID`` points (cost O(Q²), ~36x cheaper than 300)."""
    return similarity.frechet(*_aligned_positions(cell, COARSE_GRID))


@metric(
    "swept_area",
    f"L4: swept error area to the demo ({SIMILARITY_GRID} normalized-time points) "
    "and divided by the demo path length",
    "m^2, m",
)
def swept_area(cell: CellResult) -> dict[str, float]:
    """SEA and SEA / L_demo (n >= 2)."""
    run = _run(cell)
    if run.demo.n_dof < 2:
        raise NotApplicable("SEA needs at least 2 DoFs")
    a = _aligned(cell, SIMILARITY_GRID)
    area = similarity.swept_area(a.y, a.yd)
    ld = shape.path_length(run.demo.y)
    return {"area": area, "normalized": area / ld if ld > 0 else float("nan")}


# --------------------------------------------------------------------------- #
# cost
# --------------------------------------------------------------------------- #
@metric(
    "us_per_step",
    "median, 99th percentile and mean wall time per control step",
    "µs",
    timing=True,
)
def us_per_step(cell: CellResult) -> dict[str, float]:
    """Per-step wall-time statistics."""
    st = np.asarray(cell.step_times, dtype=float).reshape(-1)
    if st.size == 0:
        raise NotApplicable("no step times recorded")
    return timing.step_time_stats(st)
