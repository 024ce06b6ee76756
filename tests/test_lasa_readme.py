"""The README's LASA ranking is the committed LASA report's (issue 14).

Between ``<!-- lasa-ranks:start -->`` and ``<!-- lasa-ranks:end -->`` the README holds
:func:`dmpbench.reports.lasa_report.readme_table` of ``results/lasa``: the headline ranks over
the whole sweep, then the ranks over the new-start cells as their own row group.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from dmpbench.reports.lasa_report import readme_table

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
REPORT = ROOT / "results" / "lasa"
START, END = "<!-- lasa-ranks:start -->\n", "<!-- lasa-ranks:end -->"


def _block() -> str:
    text = README.read_text(encoding="utf-8")
    return text[text.index(START) + len(START) : text.index(END)]


def test_readme_lasa_ranking_is_generated_from_results_lasa() -> None:
    assert _block() == readme_table(REPORT)


def test_committed_lasa_report_has_the_new_start_cells_and_their_row_group() -> None:
    results = pd.read_csv(REPORT / "results.csv", usecols=["scenario"])
    names = set(results["scenario"])
    assert any(n.endswith("_startgoal_translate") for n in names)
    assert any(n.endswith("_start07") for n in names)
    assert "*new starts only*" in _block()
    assert "## New start points" in (REPORT / "index.md").read_text(encoding="utf-8")
