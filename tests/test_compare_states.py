"""``dmpbench compare`` sees the states of missing values: a changed state is a change.

A value that does not exist carries its state in ``results.csv`` (``n/a``, ``not
reached``, ``failed``, ...).  Two runs whose cell is missing in the same state agree
(n/a -> n/a, left out and counted); a cell whose state changed is reported, with
both states shown where the values would be.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from dmpbench.engine import store
from dmpbench.reports.cli import main
from dmpbench.reports.compare import _verdict, compare_runs, to_markdown, to_text
from dmpbench.reports.compare_summary import aggregate
from hypothesis import given
from hypothesis import strategies as st

from tests._run_dirs import write_run

NAN = float("nan")


def _runs(tmp_path: Path, old: list[tuple], new: list[tuple]) -> tuple[Path, Path]:
    return write_run(tmp_path / "old", old), write_run(tmp_path / "new", new)


def test_a_value_that_became_not_reached_is_a_regression_showing_the_state(
    tmp_path: Path,
) -> None:
    a, b = _runs(
        tmp_path,
        [("s", "v", "goal_error.time_to_reach", 2.5)],
        [("s", "v", "goal_error.time_to_reach", store.NOT_REACHED, "never within 1 mm")],
    )
    cmp = compare_runs(a, b)
    row = cmp.table.iloc[0]
    assert row["verdict"] == "regression" and row["state_new"] == store.NOT_REACHED
    assert "| s | v | goal_error.time_to_reach | 2.5 | not reached | – | regression |" in (
        to_markdown(cmp)
    )


@pytest.mark.parametrize(
    ("old", "new", "verdict"),
    [
        (store.NOT_APPLICABLE, store.NOT_REACHED, "changed"),
        (store.NOT_REACHED, store.NOT_APPLICABLE, "changed"),
        (store.NOT_REACHED, store.FAILED, "regression"),
        (store.NOT_APPLICABLE, store.TIMED_OUT, "regression"),
        (store.FAILED, store.NOT_REACHED, "improvement"),
        (store.TIMED_OUT, store.UNDEFINED, "improvement"),
    ],
)
def test_a_changed_state_between_missing_values_is_reported(
    tmp_path: Path, old: str, new: str, verdict: str
) -> None:
    metric = "goal_error.position"
    a, b = _runs(tmp_path, [("s", "v", metric, old)], [("s", "v", metric, new)])
    cmp = compare_runs(a, b)
    assert cmp.n_both_na == 0
    assert list(cmp.table["verdict"]) == [verdict]
    assert (cmp.table.iloc[0]["state_old"], cmp.table.iloc[0]["state_new"]) == (old, new)
    text = to_text(cmp)
    assert f"{old}  " in text and new in text  # the states print where the values would
    column = {"changed": "changed", "regression": "worse", "improvement": "better"}[verdict]
    assert aggregate(cmp).iloc[0][column] == 1  # counted in the variant x metric summary


def test_the_same_missing_state_in_both_runs_is_left_out_and_counted(tmp_path: Path) -> None:
    rows = [
        ("s", "v", "goal_error.position", 1e-3),
        ("s", "v", "goal_error.time_to_reach", store.NOT_REACHED),
        ("s", "v", "via_point_error.max", store.NOT_APPLICABLE),
    ]
    a, b = _runs(tmp_path, rows, rows)
    cmp = compare_runs(a, b)
    assert cmp.n_both_na == 2 and list(cmp.table["verdict"]) == ["unchanged"]
    assert cmp.unchanged


def test_the_gate_fails_on_a_cell_that_no_longer_finishes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = _runs(
        tmp_path,
        [("s", "v", "goal_error.position", store.NOT_REACHED)],
        [("s", "v", "goal_error.position", store.FAILED)],
    )
    assert main(["compare", str(a), str(b), "--fail-on-regression", "--cells"]) == 1
    out = capsys.readouterr().out
    assert "no change" not in out and "not reached" in out and "failed" in out


@given(
    st.sampled_from(store.MISSING_STATES),
    st.sampled_from(store.MISSING_STATES),
    st.sampled_from(("lower", "higher", "one", "neutral")),
)
def test_two_missing_values_agree_exactly_when_their_states_do(
    old: str, new: str, how: str
) -> None:
    verdict = _verdict(NAN, NAN, how, 0.1, 1e-9, 0.0, (old, new))
    assert (verdict == "n/a") == (old == new)
    if old != new:
        assert verdict in ("regression", "improvement", "changed")
