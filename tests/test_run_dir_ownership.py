"""A run directory is owned: one run at a time, only dmpbench's own files, checked on resume.

Each test reproduces one failure on real files (and, for the lock, with two real
processes).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from dmpbench.engine import store
from dmpbench.engine.sweep import run_sweep

from tests._sleepy_runs import (
    cli_command,
    files_of,
    run_args,
    run_main,
    sleepy_plugin,
)


# --------------------------------------------------------------------------- #
# one run owns a directory at a time
# --------------------------------------------------------------------------- #
def test_a_second_run_into_a_running_directory_is_refused(tmp_path: Path) -> None:
    # the first run stays in its fit until the second one has been refused (a fixed 4 s sleep
    # was not always long enough for the second interpreter to start on a loaded machine)
    release = tmp_path / "release"
    plug = sleepy_plugin(tmp_path, "lock_sleepy", fit_sleep=120.0, release=release)
    out = tmp_path / "run"
    first = subprocess.Popen(
        cli_command(
            "run",
            "--plugin",
            str(plug),
            "--scenario",
            "goal_at_start",
            "--variant",
            "lock_sleepy",
            "dmp",
            "--out",
            str(out),
            "--quiet",
        ),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not (out / store.CODE_FILE).exists():  # the first run owns the directory
            assert first.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        second = subprocess.run(
            cli_command(*run_args(out, "--overwrite")), capture_output=True, text=True, timeout=120
        )
        assert second.returncode == 2, second.stderr
        assert second.stderr.startswith("dmpbench: error: ")
        assert f"in use by another dmpbench run (pid {first.pid} on host " in second.stderr
        assert "Traceback" not in second.stderr
        assert first.poll() is None  # refused while the first run was still running
        release.touch()
        assert first.wait(timeout=120) == 0, first.stderr.read() if first.stderr else ""
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
            first.wait()
    # the first run's cells survived the second one
    assert sorted(p.name for p in (out / "cells").glob("*.csv")) == [
        "goal_at_start__dmp.csv",
        "goal_at_start__lock_sleepy.csv",
    ]


def test_resume_after_a_killed_run_takes_over_the_stale_lock(tmp_path: Path) -> None:
    plug = sleepy_plugin(tmp_path, "stale_sleepy", fit_sleep=60.0)
    out = tmp_path / "run"
    argv = [
        "run",
        "--plugin",
        str(plug),
        "--scenario",
        "goal_at_start",
        "--variant",
        "dmp",
        "stale_sleepy",
        "--out",
        str(out),
        "--quiet",
        "--cell-timeout",
        "2",
        "--allow-failed",
    ]
    proc = subprocess.Popen(cli_command(*argv), start_new_session=True, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not (out / "cells" / "goal_at_start__dmp.csv").exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / store.LOCK_FILE).exists()  # left behind, but no process holds it
    resumed = subprocess.run(
        cli_command(*argv, "--resume"), capture_output=True, text=True, timeout=120
    )
    assert resumed.returncode == 0, resumed.stderr
    meta = json.loads((out / "meta.json").read_text())
    assert meta["cells"]["goal_at_start__stale_sleepy"]["status"] == "timed_out"
    assert meta["runs"][-1]["computed_cells"] == ["goal_at_start__stale_sleepy"]


# --------------------------------------------------------------------------- #
# only new, empty or dmpbench run directories are written
# --------------------------------------------------------------------------- #
def _foreign_dir(d: Path) -> dict[str, bytes]:
    (d / "cells").mkdir(parents=True)
    (d / "trajectories").mkdir()
    (d / "results.csv").write_text("my own results\n")
    (d / "meta.json").write_text('{"mine": true}')
    (d / "cells" / "a__b.csv").write_text("precious\n")
    (d / "trajectories" / "t.csv").write_text("1,2\n")
    return files_of(d)


def test_run_refuses_a_directory_that_is_not_a_run(tmp_path: Path, capsys) -> None:
    d = tmp_path / "mine"
    before = _foreign_dir(d)
    for extra in ((), ("--overwrite",), ("--resume",)):
        code, _, err = run_main(capsys, *run_args(d, *extra))
        assert code == 2 and err.startswith("dmpbench: error: ")
        assert "not a dmpbench run directory" in err
        assert files_of(d) == before  # nothing deleted, nothing added


def test_run_out_empty_string_is_refused(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    before = _foreign_dir(tmp_path)
    code, _, err = run_main(capsys, *run_args(Path("")))
    assert code == 2 and "not a dmpbench run directory" in err
    assert files_of(tmp_path) == before


def test_an_existing_run_needs_resume_or_overwrite(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert run_main(capsys, *run_args(out))[0] == 0
    assert (out / store.MARKER_FILE).is_file()
    (out / "notes.txt").write_text("mine")
    (out / "cells" / "README").write_text("mine too")
    before = files_of(out)
    code, _, err = run_main(capsys, *run_args(out))
    assert code == 2 and "--resume" in err and "--overwrite" in err
    assert files_of(out) == before
    assert run_main(capsys, *run_args(out, "--overwrite"))[0] == 0
    assert (out / "notes.txt").read_text() == "mine"  # not dmpbench's: kept
    assert (out / "cells" / "README").read_text() == "mine too"


def test_overwrite_deletes_only_the_files_its_manifest_lists(tmp_path: Path, capsys) -> None:
    """Before: files matching dmpbench's own name patterns were deleted, foreign or not."""
    out = tmp_path / "run"
    args = ["run", "--scenario", "goal_at_start", "mirroring", "--variant", "dmp", "dmp_pp"]
    assert run_main(capsys, *args, "--out", str(out), "--quiet")[0] == 0
    foreign = {
        "trajectories/mine/data.csv": "t,y_0\n0,1\n",
        "trajectories/mirroring/notes.csv": "mine\n",
        "cells/other__thing.json": "{}",
        "cells/other__thing.csv": "a,b\n",
        "step_times/mine/x.npy": "npy",
        "cells/.x.json.123.tmp": "not a temporary file of this run",
    }
    for rel, text in foreign.items():
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        (out / rel).write_text(text)
    manifest = out / ".dmpbench-manifest"  # store.MANIFEST_FILE
    with manifest.open("a") as fh:  # lines no sweep writes: ignored
        fh.write("../outside.txt\n/etc/passwd\nnotes.txt\n")
    (tmp_path / "outside.txt").write_text("outside")
    (out / "notes.txt").write_text("mine")
    # the grid shrinks: the dmp_pp cells of the first run must go, the foreign files stay
    code, _, err = run_main(capsys, *args[:-1], "--out", str(out), "--quiet", "--overwrite")
    assert code == 0, err
    for rel, text in foreign.items():
        assert (out / rel).read_text() == text, rel
    assert (tmp_path / "outside.txt").read_text() == "outside"
    assert (out / "notes.txt").read_text() == "mine"
    assert not (out / "cells" / "mirroring__dmp_pp.json").exists()
    assert not store.trajectory_path(out, "mirroring", "dmp_pp").exists()
    assert not store.step_times_path(out, "goal_at_start", "dmp_pp").exists()
    assert set(manifest.read_text().splitlines()) == {
        f"{d}/{name}"
        for sc in ("goal_at_start", "mirroring")
        for d, name in (
            ("cells", f"{sc}__dmp.json"),
            ("cells", f"{sc}__dmp.csv"),
            ("trajectories", f"{sc}/dmp.csv"),
            ("step_times", f"{sc}/dmp.npy"),
        )
    }


def test_a_killed_sweeps_files_are_listed_before_they_are_written(tmp_path: Path) -> None:
    from dmpbench.engine import ownership as rundir

    out = tmp_path / "run"
    out.mkdir()
    files = store.cell_files(out, "s", "v")
    rundir.record_files(out, files)
    (out / store.MANIFEST_FILE).open("a").write("cells/s__w.js")  # a line cut by a kill
    assert rundir.listed_files(out) == [f.relative_to(out).as_posix() for f in files]
    rundir.record_files(out, files)  # listed once
    assert rundir.listed_files(out) == [f.relative_to(out).as_posix() for f in files]
    rundir.record_files(out, [out / "cells" / "s__w.json"])  # not glued to the cut line
    assert rundir.listed_files(out)[-1] == "cells/s__w.json"


def test_listing_a_cell_does_not_recheck_the_cells_listed_before(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """record_files compares with the manifest's lines: a sweep's cells cost the same each."""
    from dmpbench.engine import ownership as rundir

    out = tmp_path / "run"
    out.mkdir()
    for k in range(3):
        rundir.record_files(out, store.cell_files(out, f"s{k}", "v"))
    resolved = []
    real = Path.resolve
    monkeypatch.setattr(
        Path, "resolve", lambda p, *a, **kw: resolved.append(p) or real(p, *a, **kw)
    )
    rundir.record_files(out, store.cell_files(out, "s3", "v"))
    rundir.record_files(out, store.cell_files(out, "s0", "v"))  # listed already: not again
    assert resolved == []
    monkeypatch.undo()
    listed = rundir.listed_files(out)
    assert len(listed) == len(set(listed)) == 4 * len(store.cell_files(out, "s0", "v"))


# --------------------------------------------------------------------------- #
# resume validates every cell file
# --------------------------------------------------------------------------- #
def test_resume_recomputes_invalid_cells_and_says_so(tmp_path: Path, capsys) -> None:
    scs = ["goal_at_start", "mirroring", "close_endpoints"]
    vs = ["dmp", "dmp_pp"]
    fresh, out = tmp_path / "fresh", tmp_path / "run"
    args = ["run", "--scenario", *scs, "--variant", *vs, "--quiet"]
    assert run_main(capsys, *args, "--out", str(fresh))[0] == 0
    assert run_main(capsys, *args, "--out", str(out))[0] == 0
    cells = out / "cells"
    cut = cells / "goal_at_start__dmp.csv"
    cut.write_bytes(cut.read_bytes()[: len(cut.read_bytes()) // 2])  # cut in half
    (cells / "mirroring__dmp.csv").write_text("c2NlbmFyaW8sdmFyaWFudA==\nZ2FyYmFnZQ==\n")
    (cells / "close_endpoints__dmp_pp.json").write_text("[]")
    traj = store.trajectory_path(out, "mirroring", "dmp_pp")
    traj.write_text(traj.read_text().replace("1", "2", 1))  # an edited trajectory
    code, _, err = run_main(capsys, *args, "--out", str(out), "--resume")
    assert code == 0, err
    for key in (
        "goal_at_start__dmp",
        "mirroring__dmp",
        "close_endpoints__dmp_pp",
        "mirroring__dmp_pp",
    ):
        assert f"cell {key} is invalid" in err
    meta = json.loads((out / "meta.json").read_text())
    assert sorted(meta["runs"][-1]["computed_cells"]) == sorted(meta["runs"][-1]["invalid_cells"])
    assert len(meta["runs"][-1]["invalid_cells"]) == 4
    a, b = store.read_results(out), store.read_results(fresh)
    keep = ~a.metric.str.startswith("us_per_step")
    assert (
        a[keep]
        .reset_index(drop=True)
        .equals(b[~b.metric.str.startswith("us_per_step")].reset_index(drop=True))
    )


def test_read_cell_names_the_problem(tmp_path: Path) -> None:
    run_sweep(["goal_at_start"], ["dmp"], tmp_path, progress=False)
    key = "goal_at_start__dmp"
    rec, problem = store.read_cell(tmp_path, key)
    assert rec is not None and problem == ""
    assert rec["schema"] == store.CELL_SCHEMA and set(rec["checks"]) >= {"rows", "rows_sha256"}
    path = tmp_path / "cells" / f"{key}.json"
    path.write_text(path.read_text()[:40])
    assert "not readable JSON" in store.read_cell(tmp_path, key)[1]


def test_a_cell_whose_note_spans_lines_reads_back(tmp_path: Path) -> None:
    """A failed cell's note is the exception's message, which may hold newlines (quoted CSV)."""
    rows = [("goal_error", float("nan"), "ValueError: line one\nline two"), ("x", 1.0, "")]
    record = {"scenario": "s", "variant": "v", "status": "failed"}
    store.write_cell(tmp_path, record, rows, None, np.zeros(0))
    rec, problem = store.read_cell(tmp_path, store.cell_key("s", "v"))
    assert problem == "" and rec is not None and rec["checks"]["rows"] == 2
