"""The registered curve-similarity metrics of a cell against its demo (L2-L4).

Position part in pose cells; see the conventions of :mod:`dmpbench.metrics.builtin`.
"""

from __future__ import annotations

from ...scenarios.scenario import CellResult
from .. import shape, similarity
from ..registry import NotApplicable, metric
from .cell_view import COARSE_GRID, SIMILARITY_GRID, aligned, aligned_positions, cell_run


@metric(
    "dtw",
    "L2: DTW distance to the demo divided by the warping-path length (both curves "
    f"resampled on {SIMILARITY_GRID} normalized-time points)",
    "m",
)
def dtw(cell: CellResult) -> float:
    """Average matched distance of the optimal warping."""
    a = aligned(cell, SIMILARITY_GRID)
    return similarity.dtw(a.y, a.yd)[1]


@metric(
    "frechet",
    f"L3: discrete Fréchet distance to the demo ({SIMILARITY_GRID} normalized-time points)",
    "m",
)
def frechet(cell: CellResult) -> float:
    """Dog-leash distance; sensitive to overscaling."""
    a = aligned(cell, SIMILARITY_GRID)
    return similarity.frechet(a.y, a.yd)


@metric(
    "dtw_coarse",
    f"L2 on a coarse grid for large sweeps: as dtw, on {COARSE_GRID} normalized-time points",
    "m",
)
def dtw_coarse(cell: CellResult) -> float:
    """:func:`dtw` at ``COARSE_GRID`` points (cost O(Q²), ~36x cheaper than 300)."""
    return similarity.dtw(*aligned_positions(cell, COARSE_GRID))[1]


@metric(
    "frechet_coarse",
    f"L3 on a coarse grid for large sweeps: as frechet, on {COARSE_GRID} normalized-time points",
    "m",
)
def frechet_coarse(cell: CellResult) -> float:
    """:func:`frechet` at ``COARSE_GRID`` points (cost O(Q²), ~36x cheaper than 300)."""
    return similarity.frechet(*aligned_positions(cell, COARSE_GRID))


@metric(
    "swept_area",
    f"L4: swept error area to the demo ({SIMILARITY_GRID} normalized-time points) "
    "and divided by the demo path length",
    "m^2, m",
    sub_units={"area": "m²", "normalized": "m"},
)
def swept_area(cell: CellResult) -> dict[str, float]:
    """SEA and SEA / L_demo (n >= 2)."""
    run = cell_run(cell)
    if run.demo.n_dof < 2:
        raise NotApplicable("SEA needs at least 2 DoFs")
    a = aligned(cell, SIMILARITY_GRID)
    area = similarity.swept_area(a.y, a.yd)
    ld = shape.path_length(run.demo.y)
    return {"area": area, "normalized": area / ld if ld > 0 else float("nan")}
