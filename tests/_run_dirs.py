"""Valid run directories of given metric rows, written through the store (for compare tests).

``dmpbench compare`` and ``report`` refuse a ``results.csv`` that is not the
cells' rows, so a synthetic run is written the way a sweep writes one: a cell
record and rows per (scenario, variant), then ``results.csv`` and ``meta.json``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from dmpbench.engine import ownership as rundir
from dmpbench.engine import store as st

_T = "2025-01-01T00:00:00+00:00"


def write_run(path: Path, rows: Iterable[Sequence[object]]) -> Path:
    """A run directory at ``path`` whose ``results.csv`` holds ``rows``.

    Parameters
    ----------
    path : pathlib.Path
        Created.
    rows : iterable of (scenario, variant, metric, value) or (..., note)
        In order; each (scenario, variant) becomes one ``ok`` cell.  A ``value``
        that is a state name (``"not reached"``, ...) is written as a missing
        value in that state.
    """
    path.mkdir(parents=True)
    cells: dict[tuple[str, str], list[tuple[str, float | str, str]]] = {}
    for row in rows:
        sc, v, metric, value, *note = row
        shown = value if isinstance(value, str) else float(value)  # type: ignore[arg-type]
        cells.setdefault((str(sc), str(v)), []).append(
            (str(metric), shown, str(note[0]) if note else "")
        )
    records = []
    for (sc, v), cell_rows in cells.items():
        record = {
            "scenario": sc,
            "variant": v,
            "status": "ok",
            "note": "",
            "params": {},
            "n_states": 0,
            "cell_wall_time": 0.0,
            "run": "0" * 16,
        }
        rundir.record_files(path, st.cell_files(path, sc, v))
        st.write_cell(path, record, cell_rows, None, np.zeros(0))
        stored, problem = st.read_cell(path, st.cell_key(sc, v))
        assert stored is not None, problem
        records.append(stored)
    st.assemble_results(path, [st.cell_key(sc, v) for sc, v in cells])
    entry = {"id": "0" * 16, "status": "finished", "started": _T, "finished": _T}
    st.write_meta(
        path,
        code={},
        packages={},
        machine={},
        runs=[entry],
        scenarios=[],
        variants={v: {"label": v, "capabilities": []} for _, v in cells},
        records=records,
    )
    rundir.write_marker(path)
    return path
