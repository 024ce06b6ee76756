"""Results history: ``dmpbench compare``."""

from __future__ import annotations

import fnmatch
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from dmpbench.engine.sweep import run_sweep
from dmpbench.reports.cli import main
from dmpbench.reports.compare import compare_runs, direction, to_markdown
from dmpbench.variants.dmp_pp.primitive import DMPPlusPlus

from dmpbench import metrics, variants
from tests._run_dirs import write_run


def _write_run(path: Path, rows: list[tuple[str, str, str, float]]) -> Path:
    return write_run(path, rows)


def test_directions() -> None:
    assert direction("goal_error") == "lower"
    assert direction("jerk.ldlj") == "higher"
    assert direction("amplitude_ratio.z") == "one"


@pytest.mark.parametrize(
    ("metric", "how"),
    [
        # pass flags (1 = pass) and scores
        ("goal_error.reached", "higher"),
        ("via_point_error.passed", "higher"),
        ("mirroring.sign.x", "higher"),
        # genuine ratios to the demonstration
        ("peak_velocity_ratio.ratio", "one"),
        ("peak_acceleration_ratio.ratio", "one"),
        ("amplitude_ratio.overscaling", "one"),
        ("path_length_ratio", "one"),
        # a jump over the typical step is a ratio, but smaller is better
        ("acceleration_jump.ratio", "lower"),
        ("velocity_jump.ratio", "lower"),
        # informational: absolute peaks, counts, typical steps, extents
        ("peak_velocity_ratio.peak", "neutral"),
        ("peak_acceleration_ratio.demo_peak", "neutral"),
        ("angular_velocity_peak", "neutral"),
        ("via_point_error.n_counted", "neutral"),
        ("via_point_error.n_skipped", "neutral"),
        ("acceleration_jump.typical", "neutral"),
        ("motion_extent", "neutral"),
        # errors
        ("via_point_error.max", "lower"),
        ("via_point_error.phase_max", "lower"),
        ("goal_error.overrun", "lower"),
    ],
)
def test_direction_of_real_metric_names(metric: str, how: str) -> None:
    assert direction(metric) == how


def test_a_lost_pass_flag_is_a_regression_and_fails_the_cli(tmp_path: Path) -> None:
    a = _write_run(
        tmp_path / "a",
        [("s", "v", "goal_error.reached", 1.0), ("s", "v", "via_point_error.passed", 1.0)],
    )
    b = _write_run(
        tmp_path / "b",
        [("s", "v", "goal_error.reached", 0.0), ("s", "v", "via_point_error.passed", 0.0)],
    )
    verdict = {r.metric: r.verdict for r in compare_runs(a, b).table.itertuples()}
    assert verdict == {"goal_error.reached": "regression", "via_point_error.passed": "regression"}
    back = {r.metric: r.verdict for r in compare_runs(b, a).table.itertuples()}
    assert set(back.values()) == {"improvement"}
    assert main(["compare", str(a), str(b), "--fail-on-regression"]) == 1
    assert main(["compare", str(b), str(a), "--fail-on-regression"]) == 0


def test_an_absolute_peak_is_not_judged_as_best_at_one(tmp_path: Path) -> None:
    # Under best-at-one, 1.0 -> 2.0 would be a regression and 2.0 -> 1.0 an improvement.
    a = _write_run(
        tmp_path / "a",
        [("s", "v", "peak_velocity_ratio.peak", 1.0), ("s", "v", "peak_velocity_ratio.ratio", 1.0)],
    )
    b = _write_run(
        tmp_path / "b",
        [("s", "v", "peak_velocity_ratio.peak", 2.0), ("s", "v", "peak_velocity_ratio.ratio", 2.0)],
    )
    for old, new in ((a, b), (b, a)):
        cmp = compare_runs(old, new)
        verdict = {r.metric: r.verdict for r in cmp.table.itertuples()}
        assert verdict["peak_velocity_ratio.peak"] == "changed"
        assert "peak_velocity_ratio.peak" not in set(cmp.regressions["metric"])
        assert "1 changed" in cmp.summary()
    assert {r.metric: r.verdict for r in compare_runs(a, b).table.itertuples()}[
        "peak_velocity_ratio.ratio"
    ] == "regression"  # the ratio itself is still best at one
    assert main(["compare", str(a), str(b), "--fail-on-regression", "--ignore", "*.ratio"]) == 0


def test_synthetic_runs_give_the_expected_verdicts(tmp_path: Path) -> None:
    a = _write_run(
        tmp_path / "a",
        [
            ("s", "v", "goal_error", 1e-3),
            ("s", "v", "jerk.ldlj", -5.0),
            ("s", "v", "amplitude_ratio.z", 1.05),
            ("s", "v", "rmse_demo", 0.01),
            ("s", "v", "frechet", 0.2),
            ("s", "v", "us_per_step", 10.0),
            ("s", "w", "goal_error", 1e-3),
        ],
    )
    b = _write_run(
        tmp_path / "b",
        [
            ("s", "v", "goal_error", 2e-3),  # error doubled -> regression
            ("s", "v", "jerk.ldlj", -4.0),  # higher is better -> improvement
            ("s", "v", "amplitude_ratio.z", 0.96),  # |0.96-1| < |1.05-1| -> improvement
            ("s", "v", "rmse_demo", 0.0101),  # 1 % change, under threshold
            ("s", "v", "frechet", math.nan),  # cell stopped producing -> regression
            ("s", "v", "us_per_step", 100.0),  # timing ignored by default
            ("s", "x", "goal_error", 1e-3),
        ],
    )
    cmp = compare_runs(a, b)
    verdict = {(r.variant, r.metric): r.verdict for r in cmp.table.itertuples()}
    assert verdict[("v", "goal_error")] == "regression"
    assert verdict[("v", "jerk.ldlj")] == "improvement"
    assert verdict[("v", "amplitude_ratio.z")] == "improvement"
    assert verdict[("v", "rmse_demo")] == "unchanged"
    assert verdict[("v", "frechet")] == "regression"
    assert ("v", "us_per_step") not in verdict
    assert verdict[("w", "goal_error")] == "removed" and verdict[("x", "goal_error")] == "added"
    assert list(cmp.table["verdict"][:2]) == ["regression", "regression"]  # regressions first
    md = to_markdown(cmp)
    assert "| s | v | goal_error | 0.001 | 0.002 | 0.001 | regression |" in md


def test_cli_compare_exit_codes_and_markdown(tmp_path: Path, capsys) -> None:
    a = _write_run(tmp_path / "a", [("s", "v", "goal_error", 1e-3)])
    b = _write_run(tmp_path / "b", [("s", "v", "goal_error", 5e-3)])
    assert main(["compare", str(a), str(a), "--fail-on-regression"]) == 0
    assert main(["compare", str(a), str(b)]) == 0
    md = tmp_path / "cmp.md"
    assert main(["compare", str(a), str(b), "--fail-on-regression", "--markdown", str(md)]) == 1
    assert "regression" in md.read_text()
    assert main(["compare", str(a), str(tmp_path / "nope")]) == 2
    assert "is not a run directory" in capsys.readouterr().err


class _DegradedDMPPlusPlus(DMPPlusPlus):
    """DMP++ with a deliberately mis-set goal (1 cm off): a regression to catch."""

    name = "dmp_pp_degraded"
    label = "DMP++ (degraded)"

    def _start(self, y0, goal, duration):
        return super()._start(y0, goal + 0.01, duration)


@pytest.fixture
def degraded_variant():
    variants.register(_DegradedDMPPlusPlus)
    yield _DegradedDMPPlusPlus.name
    variants.unregister(_DegradedDMPPlusPlus.name)


def test_real_runs_self_comparison_and_degraded_variant(
    tmp_path: Path, degraded_variant: str
) -> None:
    scen = ["close_endpoints", "goal_at_start"]
    good = tmp_path / "good"
    run_sweep(scen, ["dmp_pp"], good, evaluate=metrics.registry.evaluate, progress=False)
    same = compare_runs(good, good)
    assert (same.table["verdict"] == "unchanged").all() and len(same.table) > 10
    bad = tmp_path / "bad"
    run_sweep(scen, [degraded_variant], bad, evaluate=metrics.registry.evaluate, progress=False)
    # the degraded code's rows under the same variant name, as a run directory of its own
    df = compare_runs(bad, bad).table
    renamed = write_run(
        tmp_path / "renamed", [(r.scenario, "dmp_pp", r.metric, r.new) for r in df.itertuples()]
    )
    cmp = compare_runs(good, renamed)
    flagged = set(cmp.regressions["metric"])
    assert any(m.startswith("goal_error") for m in flagged)
    assert np.isfinite(cmp.table["old"]).any()


# --------------------------------------------------------------------------- #
# the declared directions are the ones the former name patterns gave
# --------------------------------------------------------------------------- #
#: The name patterns ``reports/compare.py`` used before metrics declared their
#: direction (checked in this order; anything else was "lower"), kept as the reference.
_FORMER_PATTERNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("neutral", ("*.demo_peak", "peak_velocity_ratio.peak", "peak_acceleration_ratio.peak",
                 "angular_velocity_peak", "angular_acceleration_peak", "*.n_counted",
                 "*.n_skipped", "*.typical", "motion_extent",
                 # the reported (commanded) peaks beside the executed ones, and the reference step
                 "*.commanded_peak", "position_jump.reference_step")),
    ("higher", ("jerk.ldlj*", "*.ldlj", "mirroring.*", "mirroring", "*.reached", "*.passed")),
    ("one", ("amplitude_ratio", "amplitude_ratio.*", "path_length_ratio", "path_length_ratio.*",
             "peak_velocity_ratio", "peak_velocity_ratio.ratio", "peak_acceleration_ratio",
             "peak_acceleration_ratio.ratio", "*.commanded_ratio")),
)  # fmt: skip


def _former_direction(metric: str) -> str:
    for how, patterns in _FORMER_PATTERNS:
        if any(fnmatch.fnmatch(metric, p) for p in patterns):
            return how
    return "lower"


def _committed_metric_names() -> list[str]:
    root = Path(__file__).resolve().parents[1] / "results"
    names: set[str] = set()
    for suite in ("paper", "lasa", "pose"):
        path = root / suite / "results.csv"
        if path.is_file():
            names |= set(pd.read_csv(path, usecols=["metric"])["metric"])
    return sorted(names)


def test_declared_directions_equal_the_former_patterns_on_committed_results() -> None:
    names = _committed_metric_names()
    assert len(names) > 100 and "goal_error.reached" in names
    assert {n.split(".")[0] for n in names} <= set(metrics.available())  # all built-in
    declared = metrics.registry.direction
    got = {n: (declared(n), direction(n), _former_direction(n)) for n in names}
    differ = {n: d for n, d in got.items() if len(set(d)) > 1}
    assert not differ, differ


def test_timing_is_declared() -> None:
    assert metrics.get("us_per_step").timing
    assert metrics.registry.is_timing("us_per_step.median")
    assert not any(metrics.get(n).timing for n in metrics.available() if n != "us_per_step")
