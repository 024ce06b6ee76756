"""``dmpbench compare`` summarises: per variant x metric counts, scale-aware thresholds,
no n/a -> n/a rows, and two variants of one run compared cell by cell."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from dmpbench.engine.sweep import run_sweep
from dmpbench.reports.cli import main
from dmpbench.reports.compare import compare_runs
from dmpbench.reports.compare_summary import aggregate, summary_text
from hypothesis import given
from hypothesis import strategies as st

from dmpbench import metrics
from tests._run_dirs import write_run


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The same small sweep run twice by the same code."""
    runs = []
    for name in ("first", "second"):
        out = tmp_path_factory.mktemp(name)
        run_sweep(
            ["close_endpoints", "goal_at_start", "dynamic_via_points"],
            ["dmp_pp", "dmp"],
            out,
            evaluate=metrics.registry.evaluate,
            progress=False,
            overwrite=True,
        )
        runs.append(out)
    return runs[0], runs[1]


def test_two_runs_of_unchanged_code_print_a_short_no_change(
    two_runs: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = two_runs
    assert main(["compare", str(a), str(b), "--fail-on-regression"]) == 0
    out = capsys.readouterr().out
    assert len(out.splitlines()) <= 30
    assert "no change" in out.splitlines()
    assert "n/a in both left out" in out  # the cells that do not apply are counted, not listed


def test_rows_without_a_value_in_either_run_are_left_out(two_runs: tuple[Path, Path]) -> None:
    cmp = compare_runs(*two_runs)
    assert cmp.n_both_na > 0
    both_nan = cmp.table["old"].isna() & cmp.table["new"].isna()
    assert not both_nan.any()
    assert cmp.unchanged and (cmp.table["verdict"] == "unchanged").all()


def test_two_variants_of_one_run_are_compared_cell_by_cell(
    two_runs: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    a, _ = two_runs
    cmp = compare_runs(a, variants=("dmp", "dmp_pp"))
    assert set(cmp.table["variant"]) == {"dmp_pp vs dmp"}
    verdict = {(r.scenario, r.metric): r.verdict for r in cmp.table.itertuples()}
    # Fig. 1a: the classical DMP overscales the motion ~400x, DMP++ does not
    assert verdict[("close_endpoints", "amplitude_ratio.overscaling")] == "improvement"
    assert main(["compare", str(a), "--variants", "dmp", "dmp_pp"]) == 0
    out = capsys.readouterr().out
    assert "variant dmp of" in out and "dmp_pp vs dmp" in out
    assert len(out.splitlines()) <= 30


def test_an_unknown_variant_names_the_closest(
    two_runs: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    a, _ = two_runs
    assert main(["compare", str(a), "--variants", "dmp", "dmp_ppp"]) == 2
    err = capsys.readouterr().err
    assert "no variant 'dmp_ppp'" in err and "closest: dmp_pp" in err


def test_one_run_without_variants_is_a_usage_error(
    two_runs: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["compare", str(two_runs[0])]) == 2
    assert "--variants A B" in capsys.readouterr().err


def test_a_change_that_is_small_on_the_metrics_scale_is_unchanged(tmp_path: Path) -> None:
    old = [
        ("s", "v", "peak_velocity_ratio.ratio", 0.9963),  # best at one
        ("s", "v", "goal_error.position", 1e-17),  # next to errors of ~1 mm elsewhere
        ("t", "v", "goal_error.position", 1e-3),
        ("u", "v", "goal_error.position", 2e-3),
        ("s", "v", "amplitude_ratio.z", 1.05),
    ]
    new = [
        ("s", "v", "peak_velocity_ratio.ratio", 0.9953),  # |r - 1| +27 %, but 0.1 % of r
        ("s", "v", "goal_error.position", 4e-17),  # 4x, but 1e-14 of the metric's size
        ("t", "v", "goal_error.position", 1e-3),
        ("u", "v", "goal_error.position", 3e-3),  # +50 %: a regression
        ("s", "v", "amplitude_ratio.z", 0.96),  # |r - 1| 0.05 -> 0.04: better
    ]
    cmp = compare_runs(write_run(tmp_path / "a", old), write_run(tmp_path / "b", new))
    verdict = {(r.scenario, r.metric): r.verdict for r in cmp.table.itertuples()}
    assert verdict[("s", "peak_velocity_ratio.ratio")] == "unchanged"
    assert verdict[("s", "goal_error.position")] == "unchanged"
    assert verdict[("u", "goal_error.position")] == "regression"
    assert verdict[("s", "amplitude_ratio.z")] == "improvement"
    no_floor = compare_runs(tmp_path / "a", tmp_path / "b", floor=0.0)
    assert set(no_floor.regressions["metric"]) == {
        "peak_velocity_ratio.ratio",
        "goal_error.position",
    }


def test_aggregate_counts_cells_per_variant_and_metric(tmp_path: Path) -> None:
    old = [(f"s{k}", "v", "rmse_demo", 1.0) for k in range(5)] + [("s0", "w", "rmse_demo", 1.0)]
    new = [
        ("s0", "v", "rmse_demo", 2.0),  # +100 %: worse
        ("s1", "v", "rmse_demo", 3.0),  # +200 %: worse
        ("s2", "v", "rmse_demo", 0.5),  # -50 %: better
        ("s3", "v", "rmse_demo", 1.0),
        ("s4", "v", "rmse_demo", 1.0),
        ("s0", "w", "rmse_demo", 1.0),
    ]
    cmp = compare_runs(write_run(tmp_path / "a", old), write_run(tmp_path / "b", new))
    agg = aggregate(cmp)
    row = agg.loc[("v", "rmse_demo")]
    assert (row["worse"], row["better"], row["unchanged"]) == (2, 1, 2)
    assert row["median change"] == pytest.approx(0.0)  # of +1, +2, -0.5, 0, 0
    assert agg.index[0] == ("v", "rmse_demo")  # the row with a change first
    text = summary_text(cmp)
    assert "1 variant x metric row(s) with a change" in text and "no change" not in text
    assert "w" not in {line.split()[0] for line in text.splitlines()[4:]}  # unchanged: not shown


def test_only_the_top_rows_are_printed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    names = [f"rmse_demo.x{k}" for k in range(8)]
    a = write_run(tmp_path / "a", [("s", "v", m, 1.0) for m in names])
    b = write_run(tmp_path / "b", [("s", "v", m, 2.0) for m in names])
    assert main(["compare", str(a), str(b), "--top", "3"]) == 0
    out = capsys.readouterr().out
    assert "... and 5 more" in out and len(out.splitlines()) == 4 + 1 + 3 + 1
    assert main(["compare", str(a), str(b), "--top", "3", "--cells"]) == 0
    assert sum("regression" in line for line in capsys.readouterr().out.splitlines()) >= 8


@given(
    old=st.floats(0.5, 1.5),
    step=st.floats(-0.009, 0.009),
)
def test_ratio_moves_under_the_floor_are_never_changes(old: float, step: float) -> None:
    from dmpbench.reports.compare import _verdict

    new = old + step
    assert _verdict(old, new, "one", 0.1, 1e-9, 0.01 * 1.0) == "unchanged"
    assert _verdict(math.nan, math.nan, "one", 0.1, 1e-9, 0.01) == "n/a"
