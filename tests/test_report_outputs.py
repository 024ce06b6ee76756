"""The report owns ``tables/`` and ``figures/``: a rebuild leaves exactly this run's files."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from dmpbench.engine.sweep import run_sweep
from dmpbench.metrics.registry import is_timing
from dmpbench.reports.report import build_report, clear_generated, read_results
from dmpbench.reports.tables import safe_file_stem

from dmpbench import metrics


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Fig. 1a (``close_endpoints``) with DMP++ and every metric: a fig1 and a table per metric."""
    run = tmp_path_factory.mktemp("small") / "run"
    run_sweep(
        ["close_endpoints"], ["dmp_pp"], run, evaluate=metrics.registry.evaluate, progress=False
    )
    return run


def _expected_tables(run: Path) -> set[str]:
    """One Markdown and one LaTeX table per metric (family) with a value."""
    df = read_results(run)
    rows = df.loc[df["value"].notna(), "metric"]
    # timing metrics' tables go to timings/ (reports.volatile), not tables/
    names = dict.fromkeys(m.partition(".")[0] for m in rows if not is_timing(m))
    return {f"{safe_file_stem(m)}.{ext}" for m in names for ext in ("md", "tex")}


def _figures_linked(out: Path) -> set[str]:
    return set(re.findall(r"\(figures/([^)]+\.png)\)", (out / "index.md").read_text()))


def test_rebuild_after_the_metric_set_shrinks_leaves_no_stale_file(
    small_run: Path, tmp_path: Path
) -> None:
    out = tmp_path / "report"
    build_report(small_run, out)
    first = {p.name for p in (out / "tables").iterdir()}
    assert first == _expected_tables(small_run)
    assert "goal_error.md" in first and "goal_error.tex" in first

    # The same run without the goal_error family, as if the metric had been dropped.
    fewer = tmp_path / "fewer"

    def without_goal_error(cell):  # type: ignore[no-untyped-def]
        return [r for r in metrics.registry.evaluate(cell) if not r[0].startswith("goal_error")]

    run_sweep(["close_endpoints"], ["dmp_pp"], fewer, evaluate=without_goal_error, progress=False)
    # Leftovers of some older report, and a file the report does not generate.
    (out / "figures" / "fig9_gone.png").write_bytes(b"\x89PNG stale")
    (out / "tables" / "limit_violation.md").write_text("stale")
    (out / "tables" / "NOTES.txt").write_text("kept: not a generated kind")

    build_report(fewer, out)
    second = {p.name for p in (out / "tables").iterdir()}
    assert second == _expected_tables(fewer) | {"NOTES.txt"}
    assert not any(name.startswith("goal_error") for name in second)
    figures = {p.name for p in (out / "figures").iterdir()}
    assert figures == _figures_linked(out) == {"fig1_dmp_pp_vs_dmp.png", "compare_fig_1_1_dof.png"}
    assert (out / "tables" / "NOTES.txt").read_text() == "kept: not a generated kind"


def test_clear_generated_removes_only_generated_kinds(tmp_path: Path) -> None:
    tables, figures = tmp_path / "tables", tmp_path / "figures"
    (tables / "sub").mkdir(parents=True)
    figures.mkdir()
    for name in ("a.csv", "a.md", "a.tex", "keep.txt", "sub/deep.csv"):
        (tables / name).write_text("x")
    for name in ("f.png", "f.svg"):
        (figures / name).write_text("x")
    (tmp_path / "results.csv").write_text("x")  # the report's own copy: outside tables/

    removed = clear_generated(tmp_path)

    assert {p.relative_to(tmp_path).as_posix() for p in removed} == {
        "tables/a.csv",
        "tables/a.md",
        "tables/a.tex",
        "figures/f.png",
    }
    left = {p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file()}
    assert left == {"tables/keep.txt", "tables/sub/deep.csv", "figures/f.svg", "results.csv"}
    assert clear_generated(tmp_path / "absent") == []
