"""A sweep killed and corrupted at random points ends equal to an uninterrupted one.

Fixed seed.  Each round starts ``dmpbench run`` (two workers) on a few small
cells, waits until a random number of cells finished, then kills the whole
run, or one worker process, and damages a random finished cell file (cut in
half, garbage, a JSON ``[]``, an edited trajectory) or leaves a torn temporary
file.  ``--resume`` continues until the run finishes; the result must equal a
run that was never interrupted, bit for bit (timing metrics aside).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
from dmpbench.engine import store
from dmpbench.reports.report import is_timing_metric

from tests._sweep_cli import finished_cells, sweep_command

SCENARIOS = ["goal_at_start", "mirroring", "close_endpoints"]
VARIANTS = ["dmp", "dmp_pp"]
N_CELLS = len(SCENARIOS) * len(VARIANTS)
SEED = 20261216


def _command(out: Path, *extra: str) -> list[str]:
    return sweep_command(out, SCENARIOS, VARIANTS, *extra)


_finished = finished_cells


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(x) for x in text.split()]


def _damage(rng: random.Random, out: Path) -> None:
    done = _finished(out)
    if not done:  # killed before its first cell: nothing to damage
        return
    cell = rng.choice(done)
    how = rng.choice(["cut", "garbage", "empty_list", "trajectory", "torn"])
    if how == "cut":
        data = cell.read_bytes()
        cell.write_bytes(data[: len(data) // 2])
    elif how == "garbage":
        cell.write_text("c2NlbmFyaW8=\nZ2FyYmFnZQ==\n")
    elif how == "empty_list":
        cell.with_suffix(".json").write_text("[]")
    elif how == "trajectory":
        sc, v = cell.stem.split("__")
        path = store.trajectory_path(out, sc, v)
        if path.is_file():
            text = path.read_text()
            path.write_text(text[: len(text) * 2 // 3])
    else:
        (cell.parent / f".{cell.name}.999.tmp").write_text("torn")


def _comparable(out: Path) -> pd.DataFrame:
    df = store.read_results(out)
    return df[~df.metric.map(is_timing_metric)].reset_index(drop=True)


def test_killed_and_corrupted_sweeps_end_equal_to_an_uninterrupted_one(tmp_path: Path) -> None:
    rng = random.Random(SEED)
    fresh = tmp_path / "fresh"
    done = subprocess.run(_command(fresh), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr

    out = tmp_path / "run"
    resume: tuple[str, ...] = ()
    for _round in range(2):
        proc = subprocess.Popen(
            _command(out, *resume),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        target = len(_finished(out)) + rng.randint(0, 2)
        deadline = time.monotonic() + 120
        try:
            while proc.poll() is None and len(_finished(out)) < target:
                assert time.monotonic() < deadline
                time.sleep(0.002)
            if proc.poll() is None:
                workers = _children(proc.pid)
                if workers and rng.random() < 0.5:
                    os.kill(rng.choice(workers), signal.SIGKILL)  # one worker dies
                    time.sleep(rng.uniform(0.0, 0.3))
                if proc.poll() is None:
                    os.killpg(proc.pid, signal.SIGKILL)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=60)
        _damage(rng, out)
        resume = ("--resume",)

    final = subprocess.run(_command(out, "--resume"), capture_output=True, text=True, timeout=300)
    assert final.returncode == 0, final.stderr
    assert len(_finished(out)) == N_CELLS
    pd.testing.assert_frame_equal(_comparable(out), _comparable(fresh), check_exact=True)
    for f in sorted((fresh / store.TRAJECTORIES_DIR).rglob("*.csv")):
        assert (out / f.relative_to(fresh)).read_bytes() == f.read_bytes(), f
    assert not list(out.rglob("*.tmp"))
    for cell in _finished(out):  # every cell file valid
        assert store.read_cell(out, cell.stem)[1] == ""
