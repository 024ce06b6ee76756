"""``dmpbench run --suite S`` evaluates the metrics S declares, as ``reproduce`` does.

``--metric`` names the metrics instead; ``--scenario`` (scenarios chosen by name,
not by a suite) evaluates every registered metric, as a suite without a
declared list does.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from dmpbench.metrics.registry import available
from dmpbench.reports.cli import REPRODUCTIONS, build_parser, main
from dmpbench.reports.cli.common import CLIError
from dmpbench.reports.cli.suite_metrics import SUITE_METRICS, select_metrics, suite_metrics


def _metrics(*argv: str) -> list[str] | None:
    return select_metrics(build_parser().parse_args(["run", *argv, "--out", "unused"]))


@pytest.mark.parametrize("suite", sorted(SUITE_METRICS))
def test_a_suite_alone_gets_the_metrics_reproduce_evaluates(suite: str) -> None:
    assert _metrics("--suite", suite) == REPRODUCTIONS[suite].metrics()


def test_lasa_shapes_alone_are_the_lasa_suite() -> None:
    assert _metrics("--shapes", "Angle") == REPRODUCTIONS["lasa"].metrics()


def test_two_suites_get_both_lists_in_order_without_repeats() -> None:
    both = _metrics("--suite", "lasa", "--suite", "paper")
    lasa, paper = REPRODUCTIONS["lasa"].metrics(), REPRODUCTIONS["paper"].metrics()
    assert both is not None and both[: len(lasa)] == lasa
    assert both == list(dict.fromkeys([*lasa, *paper]))
    assert set(_metrics("--suite", "paper", "--suite", "perturbation") or ()) == set(available())


def test_a_suite_without_a_declared_list_and_named_scenarios_get_every_metric() -> None:
    assert suite_metrics(["someone_elses_suite"]) is None
    assert suite_metrics(["lasa", "someone_elses_suite"]) is None
    assert _metrics("--scenario", "goal_at_start") is None
    assert _metrics("--suite", "lasa", "--scenario", "goal_at_start") is None


def test_named_metrics_win_in_the_order_given() -> None:
    assert _metrics("--suite", "lasa", "--metric", "jerk,goal_error", "jerk") == [
        "jerk",
        "goal_error",
    ]


def test_an_unknown_metric_is_an_error_naming_the_closest() -> None:
    with pytest.raises(CLIError, match="unknown metric 'goal_eror'; closest: goal_error"):
        _metrics("--suite", "lasa", "--metric", "goal_eror")


def test_a_run_stores_and_evaluates_exactly_the_named_metrics(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    argv = ["run", "--scenario", "goal_at_start", "--variant", "dmp", "--out", str(out)]
    assert main([*argv, "--metric", "jerk", "goal_error", "--quiet"]) == 0
    capsys.readouterr()
    rows = pd.read_csv(out / "results.csv")
    assert list(dict.fromkeys(m.split(".")[0] for m in rows["metric"])) == ["jerk", "goal_error"]
    record = json.loads((out / "cells" / "goal_at_start__dmp.json").read_text())
    assert record["metrics"] == ["jerk", "goal_error"]
