"""Failures counted per scenario family, and failures before mean ranks."""

from __future__ import annotations

import pandas as pd
import pytest
from dmpbench.reports.lasa_families import failure_counts, family_of, family_rankings

CASES = {"a_ring": "ring", "a_line": "line", "a_goal": "dynamic_goal", "b_goal": "dynamic_goal"}


def _results() -> pd.DataFrame:
    """``good`` is worse on the metric everywhere but never fails; ``cheat`` fails a moving goal."""
    rows = []
    for sc in CASES:
        for v, err, failed in (("good", 2.0, 0.0), ("cheat", 1.0, float(sc == "a_goal"))):
            rows += [
                (sc, v, "shape_error.norm", err, ""),
                (sc, v, "failure.any", failed, ""),
                (sc, v, "failure.position_jump", failed, ""),
                (sc, v, "failure.goal_not_reached", 0.0, ""),
                (sc, v, "failure.inconsistent_state", 0.0, ""),
            ]
    return pd.DataFrame(rows, columns=["scenario", "variant", "metric", "value", "note"])


def test_cases_map_to_families() -> None:
    assert family_of("ring") == family_of("line") == "static goal"
    assert family_of("start_goal") == "new start"
    assert family_of("dynamic_goal") == "moving goal"
    assert family_of("via_point") == "via-points"
    assert family_of("something else") is None


def test_failures_are_counted_per_family_and_reason() -> None:
    counts = failure_counts(_results(), CASES, ["good", "cheat"])
    assert counts.loc["cheat", "moving goal: failed"] == 1.0
    assert counts.loc["cheat", "moving goal: cells"] == 2.0
    assert counts.loc["cheat", "moving goal: position_jump"] == 1.0
    assert counts.loc["cheat", "static goal: failed"] == 0.0
    assert counts.loc["good", "all: failed"] == 0.0


def test_a_failing_variant_never_ranks_above_one_that_does_not() -> None:
    tables = family_rankings(_results(), CASES, ["shape_error.norm"], ["good", "cheat"])
    moving, static = tables["moving goal"], tables["static goal"]
    assert list(moving.index) == ["good", "cheat"]  # despite cheat's better values
    assert moving.loc["cheat", "failed"] == pytest.approx(0.5)
    assert moving.loc["cheat", "shape_error.norm"] == 2.0  # failures first, per metric too
    assert list(static.index) == ["cheat", "good"]  # no failure there: the metric decides
    assert "new start" not in tables
