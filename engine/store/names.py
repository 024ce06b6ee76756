"""Names in a run directory: its files and folders, a cell's key and the paths of its files.

The layout is documented in ``docs/run-directory.md`` §1.
"""

from __future__ import annotations

from pathlib import Path

CELLS_DIR = "cells"
TRAJECTORIES_DIR = "trajectories"
STEP_TIMES_DIR = "step_times"
RESULTS_FILE = "results.csv"
META_FILE = "meta.json"
#: The code state of the sweep that last started in the directory (written first).
CODE_FILE = "code.json"
#: The marker file: its presence makes a directory a dmpbench run directory.
MARKER_FILE = ".dmpbench-run"
#: The lock file (``fcntl.flock``) held by the sweep writing the directory.
LOCK_FILE = ".dmpbench-lock"
#: The manifest: every cell file a sweep wrote, listed before it is written; ``--overwrite``
#: deletes these files and no others (:mod:`dmpbench.engine.ownership`).
MANIFEST_FILE = ".dmpbench-manifest"
#: Version of the cell file format (``schema`` of every cell record); 3: the record is
#: checksummed (``checks.record_sha256``).
CELL_SCHEMA = 3


def cell_key(scenario: str, variant: str) -> str:
    """File stem of a cell: ``<scenario>__<variant>``."""
    return f"{scenario}__{variant}"


def trajectory_path(out: Path, scenario: str, variant: str) -> Path:
    """``trajectories/<scenario>/<variant>.csv``."""
    return Path(out) / TRAJECTORIES_DIR / scenario / f"{variant}.csv"


def step_times_path(out: Path, scenario: str, variant: str) -> Path:
    """``step_times/<scenario>/<variant>.npy``."""
    return Path(out) / STEP_TIMES_DIR / scenario / f"{variant}.npy"


def cell_files(out: Path, scenario: str, variant: str) -> list[Path]:
    """Every file :func:`write_cell` may write for a cell (record, rows, trajectory, step times)."""
    key = cell_key(scenario, variant)
    cells = Path(out) / CELLS_DIR
    return [
        cells / f"{key}.json",
        cells / f"{key}.csv",
        trajectory_path(out, scenario, variant),
        step_times_path(out, scenario, variant),
    ]


#: What each file of a run directory holds (``meta.json``'s ``layout``).
LAYOUT = {
    "results": RESULTS_FILE,
    "trajectories": f"{TRAJECTORIES_DIR}/<scenario>/<variant>.csv (t, y_i, dy_i, ddy_i, s)",
    "step_times": f"{STEP_TIMES_DIR}/<scenario>/<variant>.npy (seconds per step)",
    "cells": f"{CELLS_DIR}/<scenario>__<variant>.json|.csv",
    "code": f"{CODE_FILE} (source file hashes of the code computing the cells)",
}
