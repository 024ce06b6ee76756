"""The committed reports open with the verdict; every table states directions; plug-ins appear."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dmpbench import plugins

from ._markdown import check_tables, markdown_tables

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
#: The paper figures' verdict tables, by the first cell of their header.
PAPER_FIGURES = ("Fig. 1 (1-DoF)", "Fig. 2 (3-D targets)", "Figs. 3-4", "Fig. 6 (kinematic")
PLUGIN_FILE = ROOT / "examples" / "linear_baseline_plugin.py"


def test_the_first_screen_of_the_paper_report_is_the_verdict_of_every_figure() -> None:
    lines = (RESULTS / "paper" / "index.md").read_text(encoding="utf-8").splitlines()
    first = "\n".join(lines[:40]) + "\n"
    tables = markdown_tables(first)
    titles = [head[0] for head, _, _ in tables]
    for fig in PAPER_FIGURES:
        assert any(t.startswith(fig) for t in titles), f"{fig} not in the first 40 lines"
    for head, _, rows in tables:
        if head[0].startswith(PAPER_FIGURES):  # complete: its last row is followed by a blank
            last = lines.index("| " + " | ".join(rows[-1]) + " |")
            assert last < 40 - 1 and lines[last + 1] == "", head[0]
    check_tables(tables, "results/paper/index.md")


@pytest.mark.parametrize("suite", ["paper", "pose"])
def test_no_generated_table_has_an_all_na_row_and_every_column_states_its_direction(
    suite: str,
) -> None:
    report = RESULTS / suite
    for md in [report / "index.md", *sorted((report / "tables").glob("*.md"))]:
        check_tables(markdown_tables(md.read_text(encoding="utf-8")), str(md.relative_to(ROOT)))


def test_the_committed_reports_have_few_table_files_and_none_per_event() -> None:
    paper = [p.name for p in (RESULTS / "paper" / "tables").iterdir()]
    assert len(paper) <= 60, len(paper)
    for suite in ("paper", "pose"):
        names = [p.name for p in (RESULTS / suite / "tables").iterdir()]
        assert not [n for n in names if ".at_" in n], suite  # events are rows, not files
        assert {Path(n).suffix for n in names} <= {".md", ".tex"}


@pytest.mark.slow
def test_a_plugin_file_appears_in_the_verdict_and_tables_of_reproduce(tmp_path: Path) -> None:
    """``reproduce --plugin`` runs the example plug-in beside the built-ins and ranks it."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    env.pop(plugins.PLUGIN_FILES_ENV, None)
    out = tmp_path / "report"
    code = "import sys; from dmpbench.reports.cli import main; sys.exit(main())"
    args = ["reproduce", "--plugin", str(PLUGIN_FILE), "--out", str(out), "--quiet"]
    proc = subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    index = (out / "index.md").read_text(encoding="utf-8")
    tables = markdown_tables(index)
    ranked = {head[0]: [r for r in rows if r[0] == "Min-jerk line"] for head, _, rows in tables}
    for fig in ("Fig. 1 (1-DoF)", "Fig. 2 (3-D targets)", "New starts (3-D)"):
        (row,) = ranked[fig]  # one row, with its mean rank among the variants
        assert float(row[-2]) >= 1.0
    assert "Min-jerk line" in (out / "tables" / "shape_error.md").read_text(encoding="utf-8")
    check_tables(tables, "index.md")
