"""Report tables: files, content, NaN handling and escaping."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from dmpbench.reports.tables import (
    format_value,
    headline_table,
    latex_escape,
    metric_table,
    to_markdown,
    write_tables,
)


@pytest.fixture
def results() -> pd.DataFrame:
    rows = [
        ("fig1_top", "dmp_pp", "goal_error.position", 1.2345e-5, ""),
        ("fig1_top", "dmp", "goal_error.position", 0.0086, ""),
        ("fig3_via", "dmp_pp", "goal_error.position", 9.3e-7, ""),
        ("fig3_via", "dmp", "goal_error.position", math.nan, "needs capability via_points"),
        ("fig1_top", "dmp_pp", "amplitude_ratio.overscaling", 0.799, ""),
        ("fig1_top", "dmp", "amplitude_ratio.overscaling", 1080.4, ""),
        ("fig3_via", "dmp_pp", "amplitude_ratio.overscaling", 1.53, ""),
        ("fig3_via", "dmp", "amplitude_ratio.overscaling", math.nan, "needs capability via_points"),
        ("fig3_via", "dmp_pp", "via_point_error.max", 0.0017, ""),
        ("fig3_via", "dmp_pp", "via_point_error.n_counted", 4.0, ""),
        ("fig1_top", "dmp_pp", "acceleration_jump.ratio", math.inf, ""),
    ]
    return pd.DataFrame(rows, columns=["scenario", "variant", "metric", "value", "note"])


def test_metric_table_is_variant_by_scenario_in_appearance_order(results) -> None:
    table = metric_table(results, "goal_error.position")
    assert list(table.index) == ["dmp_pp", "dmp"]
    assert list(table.columns) == ["fig1_top", "fig3_via"]
    assert table.loc["dmp", "fig1_top"] == 0.0086
    assert math.isnan(table.loc["dmp", "fig3_via"])
    assert math.isnan(metric_table(results, "via_point_error.max").loc["dmp", "fig1_top"])


def test_write_tables_writes_three_files_per_metric(results, tmp_path: Path) -> None:
    paths = write_tables(results, tmp_path / "tables")
    metrics = list(dict.fromkeys(results["metric"]))
    assert len(paths) == 3 * len(metrics)
    assert all(p.exists() and p.stat().st_size > 0 for p in paths)
    assert {p.name for p in paths} == {
        f"{m}.{ext}" for m in metrics for ext in ("csv", "md", "tex")
    }


def test_csv_round_trips_with_na(results, tmp_path: Path) -> None:
    write_tables(results, tmp_path, ["goal_error.position"])
    text = (tmp_path / "goal_error.position.csv").read_text()
    assert "n/a" in text
    back = pd.read_csv(tmp_path / "goal_error.position.csv", index_col=0)
    assert back.loc["dmp_pp", "fig1_top"] == pytest.approx(1.2345e-5)
    assert np.isnan(back.loc["dmp", "fig3_via"])


def test_markdown_content_and_notes(results, tmp_path: Path) -> None:
    write_tables(results, tmp_path, ["goal_error.position"])
    md = (tmp_path / "goal_error.position.md").read_text()
    lines = md.splitlines()
    assert lines[0].startswith("### goal_error.position [m, m/s, m/s^2, s]: M10")
    assert "| variant | fig1_top | fig3_via |" in lines
    assert "| :--- | ---: | ---: |" in lines
    assert "| dmp_pp | 1.234e-05 | 9.3e-07 |" in lines
    assert "| dmp | 0.0086 | n/a |" in lines
    assert "- n/a (dmp × fig3_via): needs capability via_points" in lines


def test_latex_is_booktabs_and_escaped(results, tmp_path: Path) -> None:
    write_tables(results, tmp_path, ["amplitude_ratio.overscaling", "acceleration_jump.ratio"])
    tex = (tmp_path / "amplitude_ratio.overscaling.tex").read_text()
    for cmd in ("\\toprule", "\\midrule", "\\bottomrule", "\\begin{tabular}{lrr}"):
        assert cmd in tex
    assert "variant & fig1\\_top & fig3\\_via \\\\" in tex
    assert "dmp\\_pp & 0.799 & 1.53 \\\\" in tex
    assert "dmp & 1080 & n/a \\\\" in tex
    assert "\\label{tab:amplitude_ratio.overscaling}" in tex
    assert "\\caption{amplitude\\_ratio.overscaling" in tex
    inf_tex = (tmp_path / "acceleration_jump.ratio.tex").read_text()
    assert "$\\infty$" in inf_tex


def test_latex_escape_covers_the_special_characters() -> None:
    assert latex_escape("a_b & 50% $x$ #1 {y} ~ ^ \\") == (
        "a\\_b \\& 50\\% \\$x\\$ \\#1 \\{y\\} \\textasciitilde{} \\textasciicircum{} "
        "\\textbackslash{}"
    )


def test_format_value() -> None:
    assert format_value(math.nan) == "n/a"
    assert format_value(4.0) == "4"
    assert format_value(-1.0) == "-1"
    assert format_value(1080.43) == "1080"
    assert format_value(1.23456e-7) == "1.235e-07"
    assert format_value(math.inf) == "inf"


def test_markdown_escapes_pipes() -> None:
    table = pd.DataFrame({"a|b": [1.5]}, index=pd.Index(["v|1"], name="variant"))
    md = to_markdown(table)
    assert "| v\\|1 | 1.5 |" in md
    assert "a\\|b" in md


def test_headline_table(results) -> None:
    md = headline_table(results)
    lines = md.splitlines()
    header = lines[0]
    assert header.startswith("| scenario | variant | ‖y−g‖ end [m] |")
    assert "O" in header.split(" | ")
    assert "via-point err [m]" in header
    assert "LDLJ" not in header  # not in the results: column left out
    assert len(lines) == 2 + 4  # header, alignment, four (scenario, variant) rows
    assert lines[2] == "| fig1_top | dmp_pp | 1.23e-05 | 0.799 | n/a | inf |"
    assert lines[5] == "| fig3_via | dmp | n/a | n/a | n/a | n/a |"


def test_bad_input_is_rejected(results, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="lack the column"):
        write_tables(results.drop(columns="note"), tmp_path)
    with pytest.raises(ValueError, match="duplicate"):
        write_tables(pd.concat([results, results.iloc[:1]]), tmp_path)
    with pytest.raises(ValueError, match="not in results"):
        write_tables(results, tmp_path, ["nope"])
    with pytest.raises(TypeError, match="DataFrame"):
        headline_table([])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="empty"):
        headline_table(results.iloc[:0])


@pytest.fixture
def stated(tmp_path: Path) -> pd.DataFrame:
    """Results with every kind of missing value, read back from a results.csv."""
    from dmpbench.engine import store

    rows = [
        ("close", "dmp_pp", "goal_error.overrun", 0.25, ""),
        ("close", "promp", "goal_error.overrun", store.NOT_REACHED, "ends still moving"),
        ("via", "dmp_pp", "goal_error.overrun", 0.5, ""),
        ("via", "promp", "goal_error.overrun", store.FAILED, "ValueError: boom"),
        ("via", "dmp", "goal_error.overrun", store.NOT_APPLICABLE, "needs via_points"),
        ("close", "dmp", "goal_error.overrun", store.TIMED_OUT, "timed out after 1 s"),
    ]
    path = tmp_path / "results.csv"
    path.write_text(store.rows_to_csv(rows))
    return store.read_results_file(path)


def test_every_table_tells_not_applicable_from_failures(stated, tmp_path: Path) -> None:
    write_tables(stated, tmp_path)
    md = (tmp_path / "goal_error.overrun.md").read_text()
    assert "| promp | not reached | failed |" in md
    assert "| dmp | timed out | n/a |" in md
    assert "- not reached (promp × close): ends still moving" in md
    assert "- n/a (dmp × via): needs via_points" in md and "- failed (promp × via)" in md
    csv = (tmp_path / "goal_error.overrun.csv").read_text().splitlines()
    assert csv == [
        "variant,close,via", "dmp_pp,0.25,0.5", "promp,not reached,failed", "dmp,timed out,n/a"
    ]  # fmt: skip
    tex = (tmp_path / "goal_error.overrun.tex").read_text()
    assert "promp & not reached & failed \\\\" in tex
    head = headline_table(stated, columns=[("goal_error.overrun", "overrun")])
    assert "| close | promp | not reached |" in head and "| via | dmp | n/a |" in head


def test_summary_shows_the_state_of_a_missing_value(stated) -> None:
    from dmpbench.reports.tables import summary_table

    text = summary_table(
        stated,
        rows=[("close", "goal_error.overrun", "overrun"), ("via", "goal_error.overrun", "o")],
        variant_columns=[(("promp",), "ProMP"), (("dmp",), "DMP"), (("x",), "X")],
    )
    assert "| overrun | not reached | timed out | n/a |" in text
    assert "| o | failed | n/a | n/a |" in text


def test_a_frame_without_states_prints_every_missing_value_as_na(results) -> None:
    assert "needs capability" not in to_markdown(metric_table(results, "goal_error.position"))
    assert "| dmp | 0.0086 | n/a |" in to_markdown(metric_table(results, "goal_error.position"))
