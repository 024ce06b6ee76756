"""The report: completeness, figures, and the committed paper report still matching a fresh run."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from reports.cli import paper_variants
from reports.report import build_report, compare_results, is_timing_metric, read_results
from scenarios import scenario as sc

COMMITTED = Path(__file__).resolve().parent.parent / "reports" / "paper"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_report_has_every_cell(paper_run):
    _, report_dir = paper_run
    df = read_results(report_dir)
    expected = {(s, v) for s in sc.suite("paper") for v in paper_variants()}
    assert set(zip(df.scenario, df.variant, strict=True)) == expected
    index = (report_dir / "index.md").read_text()
    for s in sc.suite("paper"):
        assert f"| {s} |" in index
    meta = json.loads((report_dir / "meta.json").read_text())
    assert set(meta["cells"]) == {f"{s}__{v}" for s, v in expected}
    # NaN values always carry a note
    assert (df[df.value.isna()].note.str.len() > 0).all()


def test_figures_are_non_empty_pngs_linked_from_index(paper_run):
    _, report_dir = paper_run
    index = (report_dir / "index.md").read_text()
    pngs = sorted((report_dir / "figures").glob("*.png"))
    names = {p.name for p in pngs}
    assert {
        "fig1_dmp_pp_vs_dmp.png",
        "fig2_displaced_targets.png",
        "fig3_dmp_pp_predictions.png",
        "fig4_dmp_pp_vs_vmp.png",
    } <= names
    for p in pngs:
        data = p.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, p
        assert f"(figures/{p.name})" in index
    assert "## Headline" in index and "dynamic_via_points" in index


def test_index_links_resolve(paper_run):
    _, report_dir = paper_run
    import re

    index = (report_dir / "index.md").read_text()
    links = re.findall(r"\]\(([^)]+)\)", index)
    assert links
    for link in links:
        assert (report_dir / link).is_file(), link


def test_committed_paper_report_matches_a_fresh_run(paper_run):
    """reports/paper/ must be regenerated (`make reproduce`) whenever results change."""
    run_dir, _ = paper_run
    assert (COMMITTED / "results.csv").is_file(), "reports/paper/results.csv is not committed"
    committed = read_results(COMMITTED)
    fresh = read_results(run_dir)
    diffs = compare_results(fresh, committed, rtol=1e-6, atol=1e-12)
    assert diffs == [], "reports/paper is stale; regenerate with `make reproduce`:\n" + "\n".join(
        diffs[:20]
    )
    for name in ("index.md", "meta.json"):
        assert (COMMITTED / name).is_file()
    for fig in (
        "fig1_dmp_pp_vs_dmp",
        "fig2_displaced_targets",
        "fig3_dmp_pp_predictions",
        "fig4_dmp_pp_vs_vmp",
    ):
        assert (COMMITTED / "figures" / f"{fig}.png").read_bytes().startswith(PNG_MAGIC)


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
