"""A cell as the built-in metrics see it: compared columns, de-duplicated run, aligned demo.

Samples, derivatives, normalized-time alignment and the pose position part follow the
conventions stated in :mod:`dmpbench.metrics.builtin` (docs/method-metrics.md §0).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from ...scenarios import demos
from ...scenarios.scenario import CellResult
from ...variants.interface import Demo, FloatArray
from ...variants.pose.data import POSE_DIM
from ..alignment import DEFAULT_GRID, central_difference, covers, dedupe, normalized_grid
from ..alignment import resample_normalized_many as _resample
from ..kinematics import executed_derivatives
from ..memo import memoized
from ..registry import NotApplicable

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


#: ``Scenario.extras`` key of the demonstration a cell is scored against (held-out demos).
REFERENCE = "reference"


@lru_cache(maxsize=256)
def _load_reference(spec: str, derivative: str) -> Demo:
    return demos.load(spec, derivative=derivative)


def reference_demo(cell: CellResult) -> Demo:
    """The demonstration the metrics compare the execution with.

    The fitted demo (``cell.demo``), unless the scenario names another one in
    ``extras["reference"]`` (a :func:`dmpbench.scenarios.demos.load` name, e.g. the held-out
    ``"lasa:Angle/3"`` of the LASA ``heldout`` cases, docs/method-scenarios.md): then every
    built-in metric that reads "the demo" (shape error, RMSE, DTW, Fréchet, amplitude and
    peak ratios) measures the execution against that demonstration instead.
    """
    spec = cell.scenario.extras.get(REFERENCE)
    if spec is None:
        return cell.demo
    if not isinstance(spec, str):
        raise ValueError(
            f"scenario '{cell.scenario.name}': extras['{REFERENCE}'] must be a demo name, "
            f"got {spec!r}"
        )
    return _load_reference(spec, cell.scenario.demo_derivative)


def _demo_part(demo: Demo, cols: slice) -> Demo:
    if cols == slice(None):
        return demo
    return Demo(demo.t, demo.y[:, cols], demo.dy[:, cols], demo.ddy[:, cols])


def dof_labels(n: int) -> list[str]:
    """Sub-metric labels of the DoFs: ``x, y, z`` up to 3, else ``q1..qn``."""
    return ["x", "y", "z"][:n] if n <= 3 else [f"q{i + 1}" for i in range(n)]


def per_dof(values: FloatArray) -> dict[str, float]:
    """``{label: value}`` of one value per DoF (:func:`dof_labels`)."""
    return {k: float(v) for k, v in zip(dof_labels(len(values)), values, strict=True)}


@dataclass(frozen=True)
class CellRun:
    """The execution's samples, de-duplicated, with time from the first sample.

    ``v`` and ``a`` are the velocity and acceleration of the executed positions
    (:func:`dmpbench.metrics.kinematics.executed_derivatives`), which every kinematic
    metric uses; ``dy`` and ``ddy`` are what the variant reported (commanded).
    """

    t: FloatArray
    s: FloatArray
    y: FloatArray
    dy: FloatArray
    ddy: FloatArray
    v: FloatArray
    a: FloatArray
    T_f: float
    goal: FloatArray
    y0: FloatArray
    demo: Demo
    cols: slice


@memoized
def cell_run(cell: CellResult) -> CellRun:
    """The compared columns (:func:`compared_columns`) of the run, goal, start and demo."""
    tr = cell.trajectory
    if tr is None:
        raise NotApplicable("no trajectory")
    cols = compared_columns(cell)
    t, s, y, dy, ddy = dedupe(tr.t, tr.s, tr.y[:, cols], tr.dy[:, cols], tr.ddy[:, cols])
    if t.size < 2:
        raise NotApplicable("trajectory has fewer than 2 distinct samples")
    v, a = executed_derivatives(t, y)
    return CellRun(
        t=t - t[0],
        s=s,
        y=y,
        dy=dy,
        ddy=ddy,
        v=v,
        a=a,
        T_f=cell.scenario.commanded_duration(cell.demo),
        goal=cell.scenario.final_goal()[cols],
        y0=cell.scenario.start(cell.demo)[cols],
        demo=_demo_part(reference_demo(cell), cols),
        cols=cols,
    )


def demo_derivatives(d: Demo) -> tuple[FloatArray, FloatArray]:
    """The demo's velocity and acceleration by central differences of its positions."""
    dy = central_difference(d.t, d.y)
    return dy, central_difference(d.t, dy)


@memoized
def reference_derivatives(cell: CellResult) -> tuple[FloatArray, FloatArray]:
    """:func:`demo_derivatives` of the compared demo of ``cell`` (:attr:`CellRun.demo`)."""
    return demo_derivatives(cell_run(cell).demo)


@dataclass(frozen=True)
class Aligned:
    """Execution and demo on one normalized-time grid (derivatives per unit u).

    The execution's ``dy`` and ``ddy`` are the executed positions' derivatives
    (:attr:`CellRun.v`, :attr:`CellRun.a`), not the reported ones.
    """

    u: FloatArray
    y: FloatArray
    dy: FloatArray
    ddy: FloatArray
    yd: FloatArray
    dyd: FloatArray
    ddyd: FloatArray


@memoized
def aligned(cell: CellResult, n_points: int = DEFAULT_GRID) -> Aligned:
    """Execution and demo on ``n_points`` of normalized time (``NotApplicable`` if short)."""
    run = cell_run(cell)
    if not covers(run.t, run.T_f):
        raise NotApplicable(f"trajectory ends at t={run.t[-1]:.4g} s, before T_f={run.T_f:.4g} s")
    d = run.demo
    dyd, ddyd = reference_derivatives(cell)
    y, dy, ddy = _resample(run.t, [(run.y, 0), (run.v, 1), (run.a, 2)], run.T_f, n_points)
    yd, dyd, ddyd = _resample(d.t, [(d.y, 0), (dyd, 1), (ddyd, 2)], d.duration, n_points)
    return Aligned(u=normalized_grid(n_points), y=y, dy=dy, ddy=ddy, yd=yd, dyd=dyd, ddyd=ddyd)


@memoized
def aligned_positions(cell: CellResult, n_points: int) -> tuple[FloatArray, FloatArray]:
    """Execution and demo positions only, on the grid of :func:`aligned` (cheaper)."""
    run = cell_run(cell)
    if not covers(run.t, run.T_f):
        raise NotApplicable(f"trajectory ends at t={run.t[-1]:.4g} s, before T_f={run.T_f:.4g} s")
    d = run.demo
    return (
        _resample(run.t, [(run.y, 0)], run.T_f, n_points)[0],
        _resample(d.t, [(d.y, 0)], d.duration, n_points)[0],
    )
