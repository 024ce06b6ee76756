"""The verdict tables: failures in words, best values, left-out rows, directions and units."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from dmpbench.reports.verdict import (
    FAILURE_KINDS,
    FAILURE_WORDS,
    PAPER_GROUPS,
    failures,
    group_table,
    groups_for,
    header,
    verdict_markdown,
)
from hypothesis import given
from hypothesis import strategies as st

from dmpbench import metrics  # noqa: F401  (registers the built-in metrics)

from ._markdown import check_tables, markdown_tables


def _results(rows: list[tuple[str, str, str, object, str]]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=["scenario", "variant", "metric", "value", "note"])


LIMITS = "runs only with limits"
FIG1 = _results(
    [
        ("close_endpoints", "dmp", "amplitude_ratio.overscaling", 1080.0, ""),
        ("close_endpoints", "dmp_pp", "amplitude_ratio.overscaling", 0.8, ""),
        ("close_endpoints", "mpc", "amplitude_ratio.overscaling", math.nan, LIMITS),
        ("goal_at_start", "dmp", "amplitude_ratio.overscaling", 0.0, ""),
        ("goal_at_start", "dmp_pp", "amplitude_ratio.overscaling", 0.68, ""),
        ("goal_at_start", "mpc", "amplitude_ratio.overscaling", math.nan, LIMITS),
        ("mirroring", "dmp", "mirroring.corr", -1.0, ""),
        ("mirroring", "dmp", "failure.goal_not_reached", 0.0, ""),
        ("mirroring", "dmp_pp", "mirroring.corr", 0.94, ""),
        ("mirroring", "dmp_pp", "failure.goal_not_reached", 1.0, ""),
        ("mirroring", "mpc", "mirroring.corr", math.nan, LIMITS),
    ]
)


def test_failures_name_each_kind_by_its_threshold() -> None:
    assert failures({"amplitude_ratio.overscaling": 1080.0}) == ["overscales"]
    assert failures({"amplitude_ratio.overscaling": 0.0}) == ["freezes"]
    assert failures({"amplitude_ratio.overscaling": 1.0, "mirroring.corr": 0.9}) == []
    assert failures({"mirroring.corr": -1.0, "failure.goal_not_reached": 1.0}) == [
        "mirrors",
        "does not settle",
    ]
    assert failures({"acceleration_jump.ratio": 592.0}) == ["steps in acceleration"]
    assert failures({"acceleration_jump.ratio": 592.0}, kinds=("mirrors",)) == []


@given(
    st.dictionaries(
        st.sampled_from(sorted({k.row for k in FAILURE_KINDS})),
        st.one_of(st.floats(allow_nan=True), st.sampled_from(["not reached", "n/a", "timed out"])),
    )
)
def test_failures_are_the_kinds_whose_test_holds(values: dict[str, object]) -> None:
    found = failures(values)  # type: ignore[arg-type]
    assert set(found) <= set(FAILURE_WORDS) and len(found) == len(set(found))
    for k in FAILURE_KINDS:
        v = values.get(k.row)
        holds = isinstance(v, float) and not math.isnan(v) and k.test(v)
        assert (k.word in found) >= holds  # a kind that holds is named (words never count)


def test_headers_state_direction_and_unit() -> None:
    assert header("E_shape", "shape_error.norm") == "E_shape ↓ [m]"
    assert header("O", "amplitude_ratio.overscaling") == "O →1 [1]"
    assert header("corr", "mirroring.corr") == "corr ↑ [1]"
    assert header("overrun", "goal_error.overrun") == "overrun ↓ [s]"


def test_group_table_marks_the_best_ranks_and_leaves_out_rows_that_do_not_apply() -> None:
    t = group_table(FIG1, PAPER_GROUPS[0], {"dmp": "DMP", "dmp_pp": "DMP++", "mpc": "MPC"})
    lines = t.markdown.splitlines()
    assert lines[0] == (
        "| Fig. 1 (1-DoF) | 1a O →1 [1] | 1b O →1 [1] | 1c shape corr. ↑ [1] | mean rank ↓ "
        "| fails |"
    )
    assert lines[2] == "| DMP++ | **0.8** | **0.68** | **0.94** | 1 | does not settle (1c) |"
    assert lines[3] == "| DMP | 1080 | 0 | -1 | 2 | overscales (1a), freezes (1b), mirrors (1c) |"
    assert len(lines) == 4  # the MPC row does not apply: left out ...
    assert t.left_out == {"runs only with limits": ["MPC"]}  # ... with its reason


def test_verdict_counts_left_out_rows_once_and_shows_state_words() -> None:
    words = FIG1.astype({"value": object})
    words.loc[(words.variant == "dmp_pp") & (words.scenario == "mirroring"), "value"] = (
        "not reached"
    )
    md = verdict_markdown(words, groups=PAPER_GROUPS[:1])
    assert "| dmp_pp | **0.8** | **0.68** | not reached | 1 | – |" in md
    assert md.count("runs only with limits") == 1
    assert "Not shown" in md and "mpc in Fig. 1" in md
    check_tables(markdown_tables(md))


def test_other_scenarios_form_one_group_of_medians() -> None:
    res = _results(
        [
            (f"lasa_{k}", v, "shape_error.norm", x, "")
            for k in range(5)
            for v, x in (("a", 0.1 * (k + 1)), ("b", 0.05 * (k + 1)))
        ]
    )
    (g,) = groups_for(list(res.scenario), res)
    assert g.title == "5 scenarios (medians)" and [c.row for c in g.columns] == ["shape_error.norm"]
    md = verdict_markdown(res)
    assert "| b | **0.15** | 1 | – |" in md and "| a | 0.3 | 2 | – |" in md


def test_verdict_rejects_empty_or_incomplete_results() -> None:
    with pytest.raises(ValueError, match="empty"):
        verdict_markdown(FIG1.iloc[:0])
    with pytest.raises(ValueError, match="lack the column"):
        verdict_markdown(FIG1.drop(columns="note"))


def test_metric_rows_declare_their_own_units() -> None:
    from dmpbench.metrics.registry import get, unit

    assert unit("goal_error.overrun") == "s" and unit("goal_error.position") == "m"
    assert unit("jerk.ldlj") == "1" and unit("peak_acceleration_ratio.peak") == "m/s²"
    assert unit("shape_error.x") == "m"  # one unit for every row
    assert get("goal_error").unit("nope") == ""  # several units, none declared for it
    assert unit("not_a_metric.x") == ""


@pytest.mark.parametrize("suite", ["paper", "pose"])
def test_every_row_with_a_value_in_the_committed_results_has_a_unit(suite: str) -> None:
    from pathlib import Path

    from dmpbench.metrics.registry import unit

    path = Path(__file__).resolve().parent.parent / "results" / suite / "results.csv"
    df = pd.read_csv(path, keep_default_na=False, na_values=["", "NaN"])
    rows = set(df.loc[df["value"].notna(), "metric"])
    assert rows and not [r for r in rows if not unit(r) and ".at_" not in r]
