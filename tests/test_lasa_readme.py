"""The README's LASA tables are the committed LASA report's.

Between ``<!-- lasa-ranks:start -->`` and ``<!-- lasa-ranks:end -->`` the README holds
:func:`dmpbench.reports.lasa_report.readme_table` of ``results/lasa``: the rank bands over the
sweep (Friedman over the shapes, Nemenyi post-hoc), then over the new-start cells as their own
row group; between ``<!-- lasa-heldout:start -->`` and ``<!-- lasa-heldout:end -->``
:func:`~dmpbench.reports.lasa_report.readme_heldout_table`: the medians with 95 % intervals
against the held-out human demonstrations.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from dmpbench.reports.lasa_report import readme_heldout_table, readme_table

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
REPORT = ROOT / "results" / "lasa"
START, END = "<!-- lasa-ranks:start -->\n", "<!-- lasa-ranks:end -->"
HELD_START, HELD_END = "<!-- lasa-heldout:start -->\n", "<!-- lasa-heldout:end -->"


def _block(start: str = START, end: str = END) -> str:
    text = README.read_text(encoding="utf-8")
    return text[text.index(start) + len(start) : text.index(end)]


def test_readme_lasa_ranking_is_generated_from_results_lasa() -> None:
    assert _block() == readme_table(REPORT)


def test_committed_lasa_report_has_the_new_start_cells_and_their_row_group() -> None:
    results = pd.read_csv(REPORT / "results.csv", usecols=["scenario"])
    names = set(results["scenario"])
    assert any(n.endswith("_startgoal_translate") for n in names)
    assert any(n.endswith("_start07") for n in names)
    assert "*new starts only*" in _block()
    assert "## New start points" in (REPORT / "index.md").read_text(encoding="utf-8")


def test_readme_heldout_table_is_generated_from_results_lasa() -> None:
    block = _block(HELD_START, HELD_END)
    assert block == readme_heldout_table(REPORT)
    assert "95 % interval" in block


def test_committed_lasa_report_has_180_heldout_cells_per_variant() -> None:
    results = pd.read_csv(REPORT / "results.csv", usecols=["scenario", "variant"])
    held = results[results["scenario"].str.contains("_heldout")].drop_duplicates()
    assert set(held.groupby("variant").size()) == {180}
    index = (REPORT / "index.md").read_text(encoding="utf-8")
    assert "## Held-out human demonstrations" in index
    assert "Friedman p-values over the shapes" in index
