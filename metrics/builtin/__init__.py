"""The registered metrics: thin wrappers mapping a cell to the array functions.

They are defined by topic and registered when this module imports them:
:mod:`~dmpbench.metrics.builtin.reaching` (M9, M10), :mod:`~dmpbench.metrics.builtin.shape`
(M1-M8, L1), :mod:`~dmpbench.metrics.builtin.smoothness` (M11-M13),
:mod:`~dmpbench.metrics.builtin.similarity` (L2-L4), :mod:`~dmpbench.metrics.builtin.verdicts`
(state consistency, position jumps, named failures) and :mod:`~dmpbench.metrics.builtin.cost`;
the cell view they share is :mod:`dmpbench.metrics.builtin.cell_view`.

Conventions (docs/method-metrics.md §0; shared by every built-in metric)

* Samples.  Repeated time stamps are dropped first (the first sample of a stamp
  is kept).  Time is measured from the first logged sample.
* Derivatives.  Executions and the demo alike use central differences of
  their *positions* (one-sided at the ends; docs/method-metrics.md §1.8), never
  the ``dy``/``ddy`` a variant reports; the reported ones enter only
  ``state_consistency`` and the ``commanded*`` sub-rows (what the paper's
  figures plot).  The jerk is the third difference of the positions.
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
  (:mod:`dmpbench.variants.pose.data`).  Every built-in metric then uses the **position part**
  (columns :data:`POSITION`, of the execution, the demo, the goal, the start and
  the via-points), so values are in metres as labelled and per-DoF rows are
  ``x, y, z``.  Orientation counterparts (degrees, rad/s) are in
  :mod:`dmpbench.metrics.pose`.
"""

from __future__ import annotations

from .cell_view import COARSE_GRID, POSITION, SIMILARITY_GRID, compared_columns, dof_labels, is_pose
from .cost import us_per_step
from .reaching import cell_via_point_errors, goal_error, via_point_error
from .shape import (
    acceleration_profile_error,
    amplitude_ratio,
    mirroring,
    motion_extent,
    path_length_ratio,
    peak_acceleration_ratio,
    peak_velocity_ratio,
    rmse_demo,
    shape_error,
    velocity_profile_error,
)
from .similarity import dtw, dtw_coarse, frechet, frechet_coarse, swept_area
from .smoothness import acceleration_jump, jerk, velocity_jump
from .verdicts import FAILURE_REASONS, failure, position_jump, state_consistency

__all__ = [
    "COARSE_GRID",
    "FAILURE_REASONS",
    "POSITION",
    "SIMILARITY_GRID",
    "acceleration_jump",
    "acceleration_profile_error",
    "amplitude_ratio",
    "cell_via_point_errors",
    "compared_columns",
    "dof_labels",
    "dtw",
    "dtw_coarse",
    "failure",
    "frechet",
    "frechet_coarse",
    "goal_error",
    "is_pose",
    "jerk",
    "mirroring",
    "motion_extent",
    "path_length_ratio",
    "peak_acceleration_ratio",
    "peak_velocity_ratio",
    "position_jump",
    "rmse_demo",
    "shape_error",
    "state_consistency",
    "swept_area",
    "us_per_step",
    "velocity_jump",
    "velocity_profile_error",
    "via_point_error",
]
