"""The metrics the LASA report ranks, tests and plots, with their titles and column labels."""

from __future__ import annotations

#: (metric row, title, headline column) ranked and plotted, in report order.
LASA_METRICS: tuple[tuple[str, str, str], ...] = (
    ("goal_error.position", "final goal error ‖y_end − g‖ [m]", "goal"),
    ("via_point_error.max", "via-point distance [m]", "via-point"),
    ("shape_error.norm", "shape error E_shape [m]", "E_shape"),
    ("rmse_demo.norm", "RMSE to the demo [m]", "RMSE"),
    ("dtw_coarse", "DTW distance to the demo [m]", "DTW"),
    ("frechet_coarse", "Fréchet distance to the demo [m]", "Fréchet"),
    ("amplitude_ratio.overscaling", "overscaling O", "O"),
    ("peak_velocity_ratio.ratio", "peak velocity ratio", "v_max"),
    ("peak_acceleration_ratio.ratio", "peak acceleration ratio", "a_max"),
    ("jerk.ldlj", "smoothness LDLJ", "LDLJ"),
)
#: Headline column label of every metric row of :data:`LASA_METRICS`.
LASA_COLUMNS: dict[str, str] = {m: c for m, _, c in LASA_METRICS}
#: The result row of a cell's failure verdict (1 = failed; docs/method-metrics.md §1.8).
FAILURE_ROW = "failure.any"
