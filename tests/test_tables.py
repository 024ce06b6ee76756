"""Report tables: one file pair per metric, events as rows, NaN handling, bold best, escaping."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest
from dmpbench.reports.metric_tables import write_tables
from dmpbench.reports.tables import format_value, latex_escape, metric_table, to_markdown
from hypothesis import given
from hypothesis import strategies as st

from dmpbench import metrics  # noqa: F401  (registers the built-in metrics)

from ._markdown import check_tables, markdown_tables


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
        ("fig1_top", "dmp_pp", "acceleration_jump.at_1.8s", 0.5, ""),
        ("fig1_top", "dmp_pp", "acceleration_jump.at_3s", 0.25, ""),
    ]
    return pd.DataFrame(rows, columns=["scenario", "variant", "metric", "value", "note"])


def test_metric_table_is_variant_by_scenario_in_appearance_order(results) -> None:
    table = metric_table(results, "goal_error.position")
    assert list(table.index) == ["dmp_pp", "dmp"]
    assert list(table.columns) == ["fig1_top", "fig3_via"]
    assert table.loc["dmp", "fig1_top"] == 0.0086
    assert math.isnan(table.loc["dmp", "fig3_via"])
    assert math.isnan(metric_table(results, "via_point_error.max").loc["dmp", "fig1_top"])


LABELS = {"dmp_pp": "DMP++", "dmp": "DMP"}


def test_write_tables_writes_one_markdown_and_latex_file_per_metric(results, tmp_path) -> None:
    paths = write_tables(results, tmp_path / "tables", LABELS)
    families = ["goal_error", "amplitude_ratio", "via_point_error", "acceleration_jump"]
    assert {p.name for p in paths} == {f"{m}.{ext}" for m in families for ext in ("md", "tex")}
    assert all(p.stat().st_size > 0 for p in paths)


def test_markdown_rows_are_cells_with_a_value_and_the_best_is_bold(results, tmp_path) -> None:
    write_tables(results, tmp_path, LABELS, ["goal_error"])
    md = (tmp_path / "goal_error.md").read_text()
    lines = md.splitlines()
    assert lines[0].startswith("### goal_error [m, m/s, m/s^2, s]: M10")
    assert "| scenario | variant | position ↓ [m] |" in lines
    assert "| fig1_top | DMP++ | **1.234e-05** |" in lines  # labels, not ids; best in bold
    assert "| fig1_top | DMP | 0.0086 |" in lines
    assert "| fig3_via | DMP++ | 9.3e-07 |" in lines  # alone in its scenario: nothing to mark
    assert not any(ln.startswith("| fig3_via | DMP |") for ln in lines)  # no value: left out
    assert "Cells without a value, not shown: 1 (needs capability via_points)." in lines
    check_tables(markdown_tables(md), "goal_error.md")


def test_values_at_events_are_rows_of_one_table(results, tmp_path) -> None:
    write_tables(results, tmp_path, LABELS, ["acceleration_jump"])
    md = (tmp_path / "acceleration_jump.md").read_text()
    assert "| scenario | variant | event t [s] | at the event ↓ [m/s²] |" in md
    assert "| fig1_top | DMP++ | 1.8 | 0.5 |" in md and "| fig1_top | DMP++ | 3 | 0.25 |" in md
    assert "at_1.8s" not in md
    check_tables(markdown_tables(md), "acceleration_jump.md")


def test_latex_is_booktabs_with_labels_units_and_bold_best(results, tmp_path) -> None:
    write_tables(results, tmp_path, LABELS, ["amplitude_ratio", "acceleration_jump"])
    tex = (tmp_path / "amplitude_ratio.tex").read_text()
    for cmd in ("\\toprule", "\\midrule", "\\bottomrule", "\\begin{tabular}{llr}"):
        assert cmd in tex
    assert "scenario & variant & overscaling $\\to 1$ [1] \\\\" in tex
    assert "fig1\\_top & DMP++ & \\textbf{0.799} \\\\" in tex
    assert "fig1\\_top & DMP & 1080 \\\\" in tex
    assert "\\label{tab:amplitude_ratio}" in tex and "\\caption{amplitude\\_ratio" in tex
    assert tex.startswith("\\begin{table}") and tex.rstrip().endswith("\\end{table}")
    inf_tex = (tmp_path / "acceleration_jump.tex").read_text()
    assert "$\\infty$" in inf_tex and "event t [s]" in inf_tex


def test_a_state_word_is_shown_as_it_is(results, tmp_path) -> None:
    words = results.astype({"value": object})
    words.loc[3, "value"] = "not reached"
    write_tables(words, tmp_path, LABELS, ["goal_error"])
    assert "| fig3_via | DMP | not reached |" in (tmp_path / "goal_error.md").read_text()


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


def test_bad_input_is_rejected(results, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="lack the column"):
        write_tables(results.drop(columns="note"), tmp_path)
    with pytest.raises(ValueError, match="duplicate"):
        write_tables(pd.concat([results, results.iloc[:1]]), tmp_path)
    with pytest.raises(ValueError, match="not in results"):
        write_tables(results, tmp_path, metrics=["nope"])


@given(
    st.lists(
        st.tuples(
            st.sampled_from(["s1", "s2", "s3"]),
            st.sampled_from(["a", "b"]),
            st.sampled_from(["shape_error.norm", "goal_error.position", "acceleration_jump.at_1s"]),
            st.one_of(st.just(math.nan), st.floats(-10, 10), st.just("not reached")),
        ),
        min_size=1,
        max_size=12,
        unique_by=lambda r: r[:3],
    )
)
def test_no_written_table_has_an_all_na_row_or_a_column_without_direction(rows) -> None:
    import tempfile

    df = pd.DataFrame(
        [(*r, "" if r[3] == r[3] else "does not apply") for r in rows],
        columns=["scenario", "variant", "metric", "value", "note"],
    )
    with tempfile.TemporaryDirectory() as tmp:
        for path in write_tables(df, Path(tmp)):
            if path.suffix == ".md":
                tables = markdown_tables(path.read_text())
                assert tables  # a file is written only for a metric with a value
                check_tables(tables, path.name)


def test_metric_tables_and_verdict_name_failures_and_leave_out_what_does_not_apply(
    tmp_path: Path,
) -> None:
    """A value that is missing because the run failed prints its state; ``n/a`` is left out."""
    from dmpbench.engine import store
    from dmpbench.reports.verdict import verdict_markdown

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
    stated = store.read_results_file(path)
    write_tables(stated, tmp_path / "tables")
    md = (tmp_path / "tables" / "goal_error.md").read_text()
    assert "| close | promp | not reached |" in md
    assert "| via | promp | failed |" in md and "| close | dmp | timed out |" in md
    assert "| via | dmp |" not in md  # does not apply: left out, counted below the table
    verdict = verdict_markdown(stated)  # no verdict column here: the cells are named, with why
    assert "promp in 2 scenarios (ends still moving)" in verdict
