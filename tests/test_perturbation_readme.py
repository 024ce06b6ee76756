"""The README's perturbation table is generated from the committed perturbation report."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from dmpbench.reports.perturbation_report import readme_table

ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- perturbation-summary:start -->\n", "<!-- perturbation-summary:end -->"


def test_readme_perturbation_table_is_the_committed_report_s() -> None:
    text = (ROOT / "README.md").read_text()
    block = text[text.index(START) + len(START) : text.index(END)]
    results = pd.read_csv(ROOT / "results" / "perturbation" / "results.csv")
    assert block == readme_table(results)
