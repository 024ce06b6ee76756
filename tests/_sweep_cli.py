"""The ``dmpbench run`` command line of the tests that kill, corrupt and resume real sweeps."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from dmpbench.engine import store


def sweep_command(
    out: Path, scenarios: Sequence[str], variants: Sequence[str], *extra: str
) -> list[str]:
    """``dmpbench run`` of ``scenarios`` x ``variants`` into ``out`` with 2 jobs, as argv."""
    return [
        sys.executable,
        "-c",
        "import sys; from dmpbench.reports.cli import main; sys.exit(main())",
        "run",
        "--scenario",
        *scenarios,
        "--variant",
        *variants,
        "--out",
        str(out),
        "--jobs",
        "2",
        "--quiet",
        *extra,
    ]


def finished_cells(out: Path) -> list[Path]:
    """Per-cell metric files: written last, they mark a cell as finished."""
    cells = out / store.CELLS_DIR
    return sorted(cells.glob("*.csv")) if cells.is_dir() else []
