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
    """The README's summary is the verdict of results/paper (reports.verdict, as index.md's)."""
    import pandas as pd
    from dmpbench.reports.verdict import variant_labels, verdict_markdown

    text = README.read_text()
    start, end = "<!-- paper-summary:start -->\n", "<!-- paper-summary:end -->"
    block = text[text.index(start) + len(start) : text.index(end)]
    paper = README.parent / "results" / "paper"
    results = pd.read_csv(paper / "results.csv", keep_default_na=False, na_values=["", "NaN"])
    labels = variant_labels(json.loads((paper / "meta.json").read_text()))
    assert block == verdict_markdown(results, labels)
    index = (paper / "index.md").read_text()
    assert block in index  # the same tables open the report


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
