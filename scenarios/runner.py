"""The runner's public names in one place, re-exported from the modules that hold them.

The runner is split by purpose: :mod:`~dmpbench.scenarios.cell` executes one
cell, :mod:`~dmpbench.scenarios.sweep` runs a grid of cells,
:mod:`~dmpbench.scenarios.store` owns the run-directory format and
:mod:`~dmpbench.scenarios.provenance` records the code state, versions and
machine.  Import from those; this module keeps scripts written against the
former single ``runner`` module working.
"""

from __future__ import annotations

from .cell import PREDICTED_PATH_SAMPLES, run_cell
from .provenance import code_state, code_version, machine_info, package_version, package_versions
from .serial import scenario_to_dict
from .store import (
    CELLS_DIR,
    META_FILE,
    NAN_NOTE,
    NAN_TEXT,
    RESULT_COLUMNS,
    RESULTS_FILE,
    STEP_TIMES_DIR,
    TRAJECTORIES_DIR,
    cell_key,
    read_trajectory,
    trajectory_columns,
    write_trajectory,
)
from .sweep import CellOutput, CellSpec, Evaluator, compute_cell, run_sweep

__all__ = [
    "CELLS_DIR",
    "META_FILE",
    "NAN_NOTE",
    "NAN_TEXT",
    "PREDICTED_PATH_SAMPLES",
    "RESULTS_FILE",
    "RESULT_COLUMNS",
    "STEP_TIMES_DIR",
    "TRAJECTORIES_DIR",
    "CellOutput",
    "CellSpec",
    "Evaluator",
    "cell_key",
    "code_state",
    "code_version",
    "compute_cell",
    "machine_info",
    "package_version",
    "package_versions",
    "read_trajectory",
    "run_cell",
    "run_sweep",
    "scenario_to_dict",
    "trajectory_columns",
    "write_trajectory",
]
