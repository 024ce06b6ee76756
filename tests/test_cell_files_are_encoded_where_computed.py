"""A cell's files are encoded where the cell was computed and written unchanged by the sweep.

The worker that evaluated a cell also formats its files (``store.encode_cell``:
trajectory CSV, step times, record, metric rows); the process driving the sweep
only writes those bytes (``store.store_cell``).  The bytes are those of the
format in docs/run-directory.md §1: ``numpy.savetxt``'s ``%.17g`` trajectory
text, ``numpy.save``'s step times, the checksummed record.
"""

from __future__ import annotations

import io
import json
import math
from functools import partial
from pathlib import Path

import numpy as np
import pytest
from dmpbench.engine import store
from dmpbench.engine.cell import _finite
from dmpbench.engine.compute import CellSpec, encode_output
from dmpbench.engine.workers import run_cells
from dmpbench.metrics.registry import evaluate
from dmpbench.scenarios import scenario as sc
from dmpbench.variants import Trajectory
from hypothesis import given, settings
from hypothesis import strategies as hs
from hypothesis.extra import numpy as hnp

#: Any double: NaN, infinities, -0.0 and subnormals included.
DOUBLES = hs.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True, width=64)


@hs.composite
def trajectories(draw: hs.DrawFn) -> Trajectory:
    n = draw(hs.integers(1, 12))
    dof = draw(hs.integers(1, 4))

    def arr(*shape: int) -> np.ndarray:
        return draw(hnp.arrays(np.float64, shape, elements=DOUBLES))

    return Trajectory(t=arr(n), s=arr(n), y=arr(n, dof), dy=arr(n, dof), ddy=arr(n, dof))


def _savetxt(traj: Trajectory) -> str:
    """The trajectory CSV as ``numpy.savetxt`` writes it (the format's definition)."""
    data = np.column_stack([traj.t, traj.y, traj.dy, traj.ddy, traj.s])
    header = ",".join(store.trajectory_columns(traj.n_dof, traj.dy.shape[1]))
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=header, comments="", fmt="%.17g")
    return buf.getvalue()


@settings(max_examples=150, deadline=None)
@given(trajectories())
def test_the_trajectory_text_is_what_savetxt_writes(traj: Trajectory) -> None:
    assert store.trajectory_text(traj) == _savetxt(traj)


@settings(max_examples=30, deadline=None)
@given(trajectories())
def test_a_written_trajectory_reads_back_to_the_same_doubles(traj: Trajectory) -> None:
    with io.BytesIO(store.trajectory_text(traj).encode()) as fh:
        data = np.loadtxt(fh, delimiter=",", skiprows=1, ndmin=2)
    want = np.column_stack([traj.t, traj.y, traj.dy, traj.ddy, traj.s])
    assert np.array_equal(data, want, equal_nan=True)
    number = ~np.isnan(want)  # a NaN is written "nan", without its sign bit
    assert np.array_equal(np.signbit(data[number]), np.signbit(want[number]))  # -0.0 stays


def _record(n_states: int) -> dict[str, object]:
    return {"scenario": 'sc, "quoted"', "variant": "v", "status": "ok", "n_states": n_states}


@settings(max_examples=25, deadline=None)
@given(
    traj=trajectories(),
    notes=hs.lists(hs.text(max_size=8), min_size=1, max_size=4),
)
def test_stored_files_are_the_encoded_bytes_and_validate(
    tmp_path_factory: pytest.TempPathFactory, traj: Trajectory, notes: list[str]
) -> None:
    out = tmp_path_factory.mktemp("cell")
    rows = [(f"m{i}", float(i) / 3, note) for i, note in enumerate(notes)]
    times = np.linspace(0.0, 1e-5, len(traj))
    files = store.encode_cell(_record(len(traj)), rows, traj, times)
    store.store_cell(out, files)
    key = store.cell_key('sc, "quoted"', "v")
    assert store.trajectory_path(out, 'sc, "quoted"', "v").read_text() == _savetxt(traj)
    npy = io.BytesIO()
    np.save(npy, times)
    assert store.step_times_path(out, 'sc, "quoted"', "v").read_bytes() == npy.getvalue()
    record, problem = store.read_cell(out, key)
    assert problem == "" and record == files.stored_record()
    rows_read = store.read_results_file(out / store.CELLS_DIR / f"{key}.csv")
    assert list(rows_read["note"]) == notes  # quoted where needed, read back as written


def test_a_note_with_carriage_returns_keeps_its_cell_valid(tmp_path: Path) -> None:
    """A ``\r`` in a quoted field is read back as written (no newline translation)."""
    traj = Trajectory(
        np.array([0.0, 0.1]),
        np.array([0.0, 1.0]),
        np.zeros((2, 1)),
        np.zeros((2, 1)),
        np.zeros((2, 1)),
    )
    notes = ["\r", "a\r\nb", "plain"]
    rows = [(f"m{i}", 1.0, note) for i, note in enumerate(notes)]
    files = store.encode_cell(_record(2), rows, traj, np.zeros(2))
    store.store_cell(tmp_path, files)
    key = store.cell_key('sc, "quoted"', "v")
    record, problem = store.read_cell(tmp_path, key)
    assert problem == "" and record == files.stored_record()
    store.assemble_results(tmp_path, [key])
    assert store.read_text(tmp_path / store.RESULTS_FILE).count("\r") == 2


def test_a_cell_without_a_trajectory_removes_stale_trajectory_files(tmp_path: Path) -> None:
    traj = Trajectory(
        t=np.zeros(2), s=np.zeros(2), y=np.zeros((2, 1)), dy=np.zeros((2, 1)), ddy=np.zeros((2, 1))
    )
    store.write_cell(tmp_path, _record(2), [("m", 1.0, "")], traj, np.zeros(1))
    failed = {**_record(0), "status": "failed"}
    store.write_cell(tmp_path, failed, [("m", store.FAILED, "boom")], None, np.zeros(0))
    assert not store.trajectory_path(tmp_path, 'sc, "quoted"', "v").exists()
    assert not store.step_times_path(tmp_path, 'sc, "quoted"', "v").exists()
    record, problem = store.read_cell(tmp_path, store.cell_key('sc, "quoted"', "v"))
    assert problem == "" and record is not None and record["status"] == "failed"


@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(np.float64, hs.integers(0, 8), elements=DOUBLES),
    hnp.arrays(np.float64, hs.integers(0, 8), elements=DOUBLES),
)
def test_the_finiteness_test_of_a_state_is_numpys(y: np.ndarray, dy: np.ndarray) -> None:
    want = bool(np.isfinite(y).all() and np.isfinite(dy).all())
    assert _finite(y, dy) is want
    assert _finite(y.reshape(1, -1), dy) is want  # 2-D: numpy decides
    assert _finite(list(y), list(dy)) is want


def test_the_finiteness_test_takes_integer_and_complex_states() -> None:
    assert _finite(np.arange(3), np.zeros(3, dtype=int))
    assert not _finite(np.array([1 + 1j, complex(math.inf, 0)]), np.zeros(2))


def test_workers_encode_the_files_the_driving_process_would() -> None:
    specs = [CellSpec(sc.get("close_endpoints"), v) for v in ("dmp", "vmp", "dmp_pp")]
    ev = partial(evaluate, names=["goal_error", "jerk"])
    encode = partial(encode_output, run="r1")
    outs = list(run_cells(specs, ev, workers=2, encode=encode))
    assert sorted(o.record["variant"] for o in outs) == ["dmp", "dmp_pp", "vmp"]
    for out in outs:
        assert out.files is not None  # sent alone: the driver stores these bytes
        assert out.rows == [] and out.trajectory is None and out.step_times.size == 0
        record = json.loads(out.files.record)
        assert record["run"] == "r1"
        assert {k: record[k] for k in out.record} == json.loads(json.dumps(out.record))
        assert record["checks"]["rows"] == store.count_csv_rows(out.files.rows.decode()) > 0
        assert out.files.trajectory is not None and out.files.step_times is not None


def test_writing_bytes_makes_the_directory_and_leaves_no_temporary_file(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b" / "x.csv"
    store.write_bytes(path, b"one")
    store.write_bytes(path, b"two")
    assert path.read_bytes() == b"two"
    with pytest.raises(TypeError):
        store.write_bytes(path, "not bytes")  # type: ignore[arg-type]
    assert path.read_bytes() == b"two"
    assert sorted(p.name for p in path.parent.iterdir()) == ["x.csv"]
