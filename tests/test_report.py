"""The report: completeness, figures, and the committed paper report still matching a fresh run."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest
from dmpbench.reports.cli import paper_variants
from dmpbench.reports.metric_tables import write_tables
from dmpbench.reports.report import build_report, compare_results, is_timing_metric, read_results
from dmpbench.reports.verdict import variant_labels
from dmpbench.scenarios import scenario as sc
from dmpbench.variants import peers

COMMITTED = Path(__file__).resolve().parent.parent / "results" / "paper"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Figures the paper report must contain (Figs. 1-4 and Fig. 6, kinematic limits).
REQUIRED_FIGURES = (
    "fig1_dmp_pp_vs_dmp.png",
    "fig2_displaced_targets.png",
    "fig3_dmp_pp_predictions.png",
    "fig4_dmp_pp_vs_vmp.png",
    "fig6_kinematic_limits.png",
)

#: The peer libraries' variants whose extra (``dmpbench[peers]``) is not installed: the committed
#: report has their rows (it is generated with the extra), a fresh run here cannot, so the
#: comparisons below then cover the built-in variants' rows only.  With the extra: every row.
ABSENT_PEERS = frozenset(p.name for p in peers.missing_peers())


def _without_absent_peers(df: pd.DataFrame, column: str | None = "variant") -> pd.DataFrame:
    """``df`` without the rows of :data:`ABSENT_PEERS` (the index when ``column`` is None)."""
    keys = df.index if column is None else df[column]
    return df[~pd.Series(keys, index=df.index).astype(str).isin(ABSENT_PEERS)]


def test_report_has_every_cell(paper_run):
    _, report_dir = paper_run
    df = read_results(report_dir)
    expected = {(s, v) for s in sc.suite("paper") for v in paper_variants()}
    assert set(zip(df.scenario, df.variant, strict=True)) == expected
    index = (report_dir / "index.md").read_text()
    for s in sc.suite("paper"):
        assert f"`{s}`" in index
    meta = json.loads((report_dir / "meta.json").read_text())
    assert set(meta["cells"]) == {f"{s}__{v}" for s, v in expected}
    # NaN values always carry a note
    assert (df[df.value.isna()].note.str.len() > 0).all()


def test_figures_are_non_empty_pngs_linked_from_index(paper_run):
    _, report_dir = paper_run
    index = (report_dir / "index.md").read_text()
    pngs = sorted((report_dir / "figures").glob("*.png"))
    names = {p.name for p in pngs}
    assert set(REQUIRED_FIGURES) <= names
    for p in pngs:
        data = p.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, p
        assert f"(figures/{p.name})" in index
    assert index.index("| Fig. 1 (1-DoF) |") < index.index("## Figures") < index.index("## Tables")


def test_index_links_resolve(paper_run):
    _, report_dir = paper_run
    import re

    index = (report_dir / "index.md").read_text()
    links = re.findall(r"\]\(([^)]+)\)", index)
    assert links
    for link in links:
        assert (report_dir / link).is_file(), link


def test_committed_paper_report_matches_a_fresh_run(paper_run):
    """results/paper/ must be regenerated (`make reproduce`) whenever results change."""
    run_dir, report_dir = paper_run
    assert (COMMITTED / "results.csv").is_file(), "results/paper/results.csv is not committed"
    committed = _without_absent_peers(read_results(COMMITTED))  # built-in rows only without peers
    fresh = read_results(run_dir)
    diffs = compare_results(fresh, committed, rtol=1e-6, atol=1e-12)
    scope = f" (without {', '.join(sorted(ABSENT_PEERS))}: no peers extra)" if ABSENT_PEERS else ""
    assert diffs == [], f"results/paper is stale{scope}; regenerate with `make reproduce`:\n" + (
        "\n".join(diffs[:20])
    )
    for name in ("index.md", "meta.json"):
        assert (COMMITTED / name).is_file()
    for fig in REQUIRED_FIGURES:
        assert (COMMITTED / "figures" / fig).read_bytes().startswith(PNG_MAGIC)
    committed_figs = {p.name for p in (COMMITTED / "figures").glob("*.png")}
    fresh_figs = {p.name for p in (report_dir / "figures").glob("*.png")}
    assert committed_figs == fresh_figs, "results/paper/figures is stale; run `make reproduce`"


def test_committed_paper_tables_match_a_fresh_report(paper_run, tmp_path):
    """results/paper/tables/ holds exactly the tables a fresh run writes.

    The file set must be equal (no stale table of a metric the results no longer
    have); the tables, rounded for display, must be exactly what the committed
    results.csv renders to (its numbers are checked against the fresh run above).
    """
    _, report_dir = paper_run
    committed_dir, fresh_dir = COMMITTED / "tables", report_dir / "tables"
    committed = {p.name for p in committed_dir.iterdir() if p.is_file()}
    fresh = {p.name for p in fresh_dir.iterdir() if p.is_file()}
    stale, missing = sorted(committed - fresh), sorted(fresh - committed)
    assert committed == fresh, (
        "results/paper/tables is stale; regenerate with `make reproduce`: "
        f"{len(stale)} only committed {stale[:6]}, {len(missing)} only fresh {missing[:6]}"
    )
    rendered = tmp_path / "tables"
    labels = variant_labels(json.loads((COMMITTED / "meta.json").read_text()))
    write_tables(read_results(COMMITTED), rendered, labels)
    for name in sorted(committed):
        assert (committed_dir / name).read_text() == (rendered / name).read_text(), name


def test_compare_results_detects_changes():
    a = pd.DataFrame(
        {
            "scenario": ["s", "s", "s"],
            "variant": ["v", "v", "v"],
            "metric": ["x", "y", "us_per_step.median"],
            "value": [1.0, math.nan, 5.0],
            "note": ["", "n/a", ""],
        }
    )
    b = a.copy()
    b.loc[2, "value"] = 50.0  # timing: ignored
    assert compare_results(a, b) == []
    b.loc[0, "value"] = 1.0 + 1e-3
    assert len(compare_results(a, b)) == 1
    assert compare_results(a, b.iloc[1:]) == ["only in first: ('s', 'v', 'x')"]
    assert is_timing_metric("us_per_step.p99") and not is_timing_metric("goal_error.position")


def test_build_report_rejects_a_non_results_directory(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"results\.csv"):
        build_report(tmp_path, tmp_path / "out")
