"""The interpreted code is a reference: without the JIT a cell gives the compiled numbers.

numba compiles the same Python functions that run with ``NUMBA_DISABLE_JIT=1``, so every
compiled entry point can be debugged, stepped through and covered as Python.  For each cell of
``tests/_compiled_cells.py`` (cells that reach every compiled path: goal moves, via-point
groups added and moved, the kinematic-limits MPC, poses), a
subprocess with the JIT disabled computes every metric, and the values must equal the compiled
ones to 1e-12 relative.  The long cells (the MPC's 2500 cycles, the pose
DMP++'s 1500) run with a control period 8x and 5x as long, so that the interpreted run
takes seconds: the comparison holds for any cell, not only the committed ones.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys

import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.metrics.registry import evaluate
from dmpbench.reports.report import is_timing_metric
from dmpbench.scenarios.scenario import get

from tests._compiled_cells import PAIRS

#: Control period multipliers of the cells that would take a minute interpreted.
LONGER_PERIOD = {"kinematic_limits": 8, "pose_box_displaced": 5, "pose_packing_obstacle": 5}
CELLS = PAIRS

SCRIPT = """
import dataclasses, json, sys
from dmpbench.engine.cell import run_cell
from dmpbench.metrics.registry import evaluate
from dmpbench.scenarios.scenario import get
scenario, name, factor = sys.argv[1], sys.argv[2], float(sys.argv[3])
sc = get(scenario)
cell = run_cell(dataclasses.replace(sc, dt=sc.dt * factor), name)
def number(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return str(value)
values = {m: number(v) for m, v, _ in evaluate(cell)}
print(json.dumps({"status": cell.status, "note": cell.note, "values": values}))
"""


def _values(scenario: str, name: str) -> tuple[str, dict[str, float]]:
    sc = get(scenario)
    sc = dataclasses.replace(sc, dt=sc.dt * LONGER_PERIOD.get(scenario, 1))
    cell = run_cell(sc, name)
    return cell.status, {m: _number(v) for m, v, _ in evaluate(cell)}


def _number(value: object) -> float | str:
    """A metric's value, or the name of its state (``n/a``, ``not reached``, ...) if it has none."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(value)


def _interpreted(scenario: str, name: str) -> dict[str, object]:
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    factor = str(LONGER_PERIOD.get(scenario, 1))
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, scenario, name, factor],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    return dict(json.loads(done.stdout.splitlines()[-1]))


def _same(a: float | str, b: float | str) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b or abs(a - b) <= 1e-12 * max(abs(a), abs(b))


@pytest.mark.parametrize(("scenario", "name"), CELLS, ids=[f"{s}-{n}" for s, n in CELLS])
def test_interpreted_cell_gives_the_compiled_numbers(scenario: str, name: str) -> None:
    status, compiled = _values(scenario, name)
    assert status == "ok"
    result = _interpreted(scenario, name)
    assert result["status"] == "ok", result["note"]
    interpreted = dict(result["values"])  # type: ignore[call-overload]
    assert interpreted.keys() == compiled.keys()
    values = [m for m in compiled if not is_timing_metric(m)]
    assert len(values) > 20  # the cell computed its metrics
    differ = {
        m: (compiled[m], interpreted[m]) for m in values if not _same(compiled[m], interpreted[m])
    }
    assert differ == {}


def test_the_cells_disable_the_jit_in_the_subprocess() -> None:
    """The reference run really is interpreted: its compiled functions are plain Python."""
    code = (
        "from dmpbench.variants.compiled.jit import COMPILED; "
        "print(sum(hasattr(f, 'signatures') for f in COMPILED), len(COMPILED))"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    dispatchers, total = map(int, done.stdout.split())
    assert total > 50 and dispatchers == 0
