"""A ``dmpbench run`` killed with SIGKILL mid-sweep, then resumed, loses nothing.

The sweep runs as a real subprocess (with worker processes, ``--jobs 2``) in its
own session, so the kill takes the whole process group down at once, as an
out-of-memory kill or a lost node would.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
from dmpbench.engine.store import read_results_file
from dmpbench.reports.report import is_timing_metric
from dmpbench.scenarios import scenario as registry

from tests._sweep_cli import finished_cells, sweep_command

#: 2 variants x the 8 paper scenarios they run (all but Fig. 6's kinematic limits):
#: a few seconds of work, so the kill lands mid-run.
SCENARIOS = [
    n for n in registry.suite("paper") if "kinematic_limits" not in registry.get(n).capabilities
]
VARIANTS = ["dmp", "dmp_pp"]
N_CELLS = len(SCENARIOS) * len(VARIANTS)


def _command(out: Path, *extra: str) -> list[str]:
    return sweep_command(out, SCENARIOS, VARIANTS, *extra)


_finished = finished_cells


def _comparable(path: Path) -> pd.DataFrame:
    df = read_results_file(path)  # the store's reader and NaN rule
    return df[~df.metric.map(is_timing_metric)].reset_index(drop=True)


def _kill_after_two_cells(out: Path) -> int:
    proc = subprocess.Popen(
        _command(out),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the workers die with it
    )
    try:
        deadline = time.monotonic() + 60.0
        while len(_finished(out)) < 2:
            assert proc.poll() is None, f"the run ended (exit {proc.returncode}) before the kill"
            assert time.monotonic() < deadline, "no cell finished within 60 s"
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:  # the test failed before the kill: do not leave it running
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    return proc.pid


def test_sigkilled_run_resumes_without_losing_or_recomputing_cells(tmp_path: Path) -> None:
    killed, fresh = tmp_path / "killed", tmp_path / "fresh"
    reference = subprocess.Popen(  # the uninterrupted run, alongside (it is independent)
        _command(fresh), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    try:
        pid = _kill_after_two_cells(killed)
    finally:
        _, err = reference.communicate(timeout=120)
    assert reference.returncode == 0, err

    done = _finished(killed)
    assert 2 <= len(done) < N_CELLS, f"{len(done)} of {N_CELLS} cells finished before the kill"
    assert not (killed / "results.csv").exists()  # assembled only at the end
    # the killed run is on record: its entry, written at its start, still says "running"
    (entry,) = json.loads((killed / "meta.json").read_text())["runs"]
    assert (entry["status"], entry["pid"], entry["finished"]) == ("running", pid, None)
    assert "--jobs" in entry["argv"] and entry["mode"] == "fresh"
    kept = {p: p.stat().st_mtime_ns for p in done}
    kept |= {p.with_suffix(".json"): p.with_suffix(".json").stat().st_mtime_ns for p in done}

    resumed = subprocess.run(
        _command(killed, "--resume"), capture_output=True, text=True, timeout=120
    )
    assert resumed.returncode == 0, resumed.stderr

    # nothing lost: every cell, and the same results as the uninterrupted run
    assert len(_finished(killed)) == N_CELLS
    a, b = _comparable(killed / "results.csv"), _comparable(fresh / "results.csv")
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert not list(killed.rglob("*.tmp"))
    # nothing recomputed: the cells finished before the kill kept their files
    assert {p: p.stat().st_mtime_ns for p in kept} == kept
    runs = json.loads((killed / "meta.json").read_text())["runs"]
    # the resume marked the killed run interrupted, counting the cells it finished
    assert [(r["mode"], r["status"]) for r in runs] == [
        ("fresh", "interrupted"),
        ("resume", "finished"),
    ]
    assert runs[0]["id"] == entry["id"] and runs[0]["finished"] is None and runs[0]["noticed"]
    assert sorted(runs[0]["computed_cells"]) == sorted(p.stem for p in done)
    assert runs[0]["cells"]["computed"] == len(done)
    assert set(runs[1]["computed_cells"]) == {p.stem for p in _finished(fresh)} - {
        p.stem for p in done
    }
    assert runs[1]["cells"]["reused"] == len(done)
    for f in sorted((fresh / "trajectories").rglob("*.csv")):  # executed trajectories, bitwise
        assert (killed / f.relative_to(fresh)).read_bytes() == f.read_bytes()
