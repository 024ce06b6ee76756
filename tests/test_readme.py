"""The README's code example runs and prints what it says."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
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


def test_readme_performance_table_gives_the_baseline_instruction_counts() -> None:
    """The instruction column is the committed baseline's (.ci/readme_performance.py)."""
    root = README.parent
    baseline = json.loads((root / "tests" / "benchmarks" / "instructions.json").read_text())
    text = README.read_text(encoding="utf-8")
    block = text[
        text.index("<!-- performance-table:start -->") : text.index(
            "<!-- performance-table:end -->"
        )
    ]
    spec = importlib.util.spec_from_file_location(
        "readme_performance", root / ".ci" / "readme_performance.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for label, key in module.ROWS:
        n = baseline["benchmarks"][key]["instructions"]
        assert f"| {label} | {n:,.0f} |" in block, (label, key)
