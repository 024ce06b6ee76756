"""The README's code example runs and prints what it says."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "README.md has no python example"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks[0], "README.md", "exec"), {})
    assert out.getvalue().strip() == "[1.15 0.1 ]"


def test_readme_summary_matches_the_committed_paper_report() -> None:
    """The README's summary table is regenerated from results/paper/results.csv."""
    import pandas as pd
    from dmpbench.reports.tables import summary_table

    text = README.read_text()
    start, end = "<!-- paper-summary:start -->\n", "<!-- paper-summary:end -->"
    block = text[text.index(start) + len(start) : text.index(end)]
    results = README.parent / "results" / "paper" / "results.csv"
    fresh = summary_table(pd.read_csv(results, keep_default_na=False, na_values=["", "NaN"]))
    assert block == fresh
