"""Where a metric's declared direction decides a verdict.

Compare's regression flags, the LASA rankings (mean badness, "worst") and the box-plot
readings are checked on cases that separate the plausible wrong rules.  For a ratio best at 1
the right badness is ``|value - 1|``; the wrong rules ``value - 1``, ``value`` (treated as an
error) and ``-value`` (treated as a score) each flip at least one verdict below:

========== ========== ============ ============ =========== ===========
old -> new  |v - 1|    v - 1        v            -v
========== ========== ============ ============ =========== ===========
1.0 -> 0.5 regression improvement  improvement  regression
0.8 -> 1.1 improvement regression  regression   improvement
1.2 -> 0.8 unchanged   improvement improvement  regression
========== ========== ============ ============ =========== ===========
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from dmpbench.metrics.registry import direction as declared
from dmpbench.reports.compare import compare_runs
from dmpbench.reports.figures.lasa import box_plot
from dmpbench.reports.lasa_rankings import badness, ranking

from tests._run_dirs import write_run

RATIO = "peak_velocity_ratio.ratio"  # declared best at 1
ERROR = "shape_error.norm"  # lower is better
SCORE = "jerk.ldlj"  # higher is better


def test_the_metrics_used_here_declare_the_expected_directions() -> None:
    assert declared(RATIO) == "one"
    assert declared("amplitude_ratio.overscaling") == "one"
    assert declared(ERROR) == "lower"
    assert declared(SCORE) == "higher"


def _write_run(path: Path, rows: list[tuple[str, str, str, float]]) -> Path:
    return write_run(path, rows)


#: (metric, old, new, verdict): the ratio cases of the module table plus error and score cases
#: that a swapped "lower"/"higher" would flip.
CASES = [
    (RATIO, 1.0, 0.5, "regression"),
    (RATIO, 0.8, 1.1, "improvement"),
    (RATIO, 1.2, 0.8, "unchanged"),
    (RATIO, 0.5, 1.0, "improvement"),
    (RATIO, 1.0, 1.6, "regression"),
    (ERROR, 0.01, 0.02, "regression"),
    (ERROR, 0.02, 0.01, "improvement"),
    (SCORE, -6.0, -5.0, "improvement"),
    (SCORE, -5.0, -6.0, "regression"),
]


def test_compare_verdicts_follow_the_declared_direction(tmp_path: Path) -> None:
    old = [(f"s{k}", "v", m, a) for k, (m, a, _, _) in enumerate(CASES)]
    new = [(f"s{k}", "v", m, b) for k, (m, _, b, _) in enumerate(CASES)]
    cmp = compare_runs(_write_run(tmp_path / "a", old), _write_run(tmp_path / "b", new))
    got = {(r.scenario, r.metric): r.verdict for r in cmp.table.itertuples()}
    for k, (m, a, b, verdict) in enumerate(CASES):
        assert got[(f"s{k}", m)] == verdict, (m, a, b)
    assert set(cmp.regressions["scenario"]) == {
        f"s{k}" for k, c in enumerate(CASES) if c[3] == "regression"
    }


def test_badness_per_direction() -> None:
    v = np.array([0.5, 0.8, 1.0, 1.1, 1.2])
    np.testing.assert_allclose(badness(v, "one"), [0.5, 0.2, 0.0, 0.1, 0.2])
    np.testing.assert_array_equal(badness(v, "lower"), v)
    np.testing.assert_array_equal(badness(v, "higher"), -v)
    with pytest.raises(ValueError, match="unknown direction"):
        badness(v, "sideways")


def _results(metric: str, values: dict[str, list[float]]) -> pd.DataFrame:
    rows = [
        (f"s{k}", variant, metric, x, "")
        for variant, xs in values.items()
        for k, x in enumerate(xs)
    ]
    return pd.DataFrame(rows, columns=["scenario", "variant", "metric", "value", "note"])


#: Mean |v - 1|: a 0, c 0.2, b 0.5 -> a, c, b.  v - 1 ranks b, a, c; v ranks b, a, c; -v
#: ranks c, a, b.  Worst of d: 0.6 (|-0.4| > |0.3|), but 1.3 under v - 1, v and 0.6 under -v.
RATIO_VALUES = {"a": [1.0, 1.0], "b": [0.5, 0.5], "c": [1.3, 0.9], "d": [0.6, 1.3]}


def test_ranking_of_a_ratio_orders_by_mean_distance_from_one() -> None:
    table = ranking(_results(RATIO, RATIO_VALUES), RATIO)
    assert list(table.index) == ["a", "c", "d", "b"]  # d: mean |r - 1| 0.35
    assert list(table["rank"]) == [1.0, 2.0, 3.0, 4.0]
    np.testing.assert_allclose(table["mean |r-1|"], [0.0, 0.2, 0.35, 0.5])
    assert table.loc["d", "worst"] == 0.6
    assert table.loc["c", "worst"] == 1.3
    assert table.loc["b", "worst"] == 0.5


def test_ranking_of_an_error_and_of_a_score() -> None:
    values = {"a": [0.1, 0.3], "b": [0.05, 0.5], "c": [0.2, 0.25]}
    err = ranking(_results(ERROR, values), ERROR)
    assert list(err.index) == ["a", "c", "b"]  # means 0.2, 0.225, 0.275
    assert err.loc["b", "worst"] == 0.5
    score = ranking(_results(SCORE, values), SCORE)
    assert list(score.index) == ["b", "c", "a"]  # higher is better
    assert score.loc["b", "worst"] == 0.05
    assert "mean |r-1|" not in err.columns and "mean |r-1|" not in score.columns


def test_ranking_ties_break_on_the_median_badness() -> None:
    # equal mean |r - 1| (0.25, exact in binary); medians of |r - 1|: x 0.25, y 0.125
    values = {"x": [0.75, 1.25, 0.75, 1.25], "y": [1.125, 1.125, 0.375, 1.125]}
    table = ranking(_results(RATIO, values), RATIO)
    assert list(table.index) == ["y", "x"]


def test_box_plot_reading_names_best_and_worst_by_distance_from_one(tmp_path: Path) -> None:
    values = {"dmp": [1.0, 1.05, 0.95], "vmp": [0.5, 0.55, 0.6], "dmp_pp": [1.15, 1.2, 0.8]}
    fig = box_plot(_results(RATIO, values), RATIO, "ratio", list(values), tmp_path / "b.png")
    assert fig is not None and fig.path.is_file()
    # medians of |r - 1|: DMP 0.05, DMP++ 0.2, VMP 0.45 (v - 1 would make VMP the best)
    assert fig.reading.startswith("Best median |r−1|: DMP (0.05); worst: VMP (0.45)")
    score = box_plot(_results(SCORE, values), SCORE, "ldlj", list(values), tmp_path / "s.png")
    assert score is not None
    assert score.reading.startswith("Best median: DMP++ (1.15); worst: VMP (0.55)")
