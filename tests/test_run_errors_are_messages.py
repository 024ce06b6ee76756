"""Bad output directories, full disks, cells that never return: messages, not tracebacks."""

from __future__ import annotations

import errno
import json
import os
import shutil
import time
from pathlib import Path

import pytest
from dmpbench.engine import store
from dmpbench.engine.integrity import DamagedRunError, check_run

from tests._sleepy_runs import (
    files_of,
    run_args,
    run_main,
    sleepy_plugin,
)


# --------------------------------------------------------------------------- #
# errors are messages
# --------------------------------------------------------------------------- #
def test_out_naming_a_file_is_a_message(tmp_path: Path, capsys) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = run_main(capsys, *run_args(f))
    assert code == 2 and err.startswith("dmpbench: error: ") and "Traceback" not in err
    assert f.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_out_is_a_message(tmp_path: Path, capsys) -> None:
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        code, _, err = run_main(capsys, *run_args(d))
    finally:
        d.chmod(0o700)
    assert code == 2 and err.startswith("dmpbench: error: ")


def test_full_disk_is_a_message_and_keeps_the_run(tmp_path: Path, capsys, monkeypatch) -> None:
    out = tmp_path / "run"
    assert run_main(capsys, *run_args(out))[0] == 0
    (out / "cells" / "mirroring__dmp.csv").unlink()  # one cell to recompute
    before = files_of(out)

    real_open = Path.open

    def full(path, mode="r", *args, **kwargs):
        if set(mode) & set("wax+"):
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real_open(path, mode, *args, **kwargs)

    monkeypatch.setattr(Path, "open", full)  # every file the store writes (write_text/_bytes too)
    code, _, err = run_main(capsys, *run_args(out, "--resume"))
    assert code == 2 and err.startswith("dmpbench: error: ") and "No space left" in err
    after = files_of(out)
    after.pop(store.LOCK_FILE, None), before.pop(store.LOCK_FILE, None)
    for name in set(after) - set(before):  # only the recomputed cell's own files are new
        assert "mirroring/dmp" in name, name
    assert {k: v for k, v in after.items() if k in before} == before
    assert not list(out.rglob("*.tmp"))


# --------------------------------------------------------------------------- #
# failed cells, time limits, worker cap
# --------------------------------------------------------------------------- #
def test_a_cell_that_never_returns_is_stopped(tmp_path: Path, capsys) -> None:
    plug = sleepy_plugin(tmp_path, "forever_sleepy", step_sleep=3600.0)
    for jobs in ("1", "2"):
        out = tmp_path / f"run{jobs}"
        argv = [
            "run",
            "--plugin",
            str(plug),
            "--scenario",
            "goal_at_start",
            "mirroring",
            "--variant",
            "forever_sleepy",
            "dmp",
            "--out",
            str(out),
            "--quiet",
            "--jobs",
            jobs,
            "--cell-timeout",
            "1.5",
        ]
        t0 = time.monotonic()
        code, _, err = run_main(capsys, *argv)
        assert time.monotonic() - t0 < 60
        assert code == 1, err
        assert "timed out" in err and "1.5 s" in err and "--allow-failed" in err
        meta = json.loads((out / "meta.json").read_text())
        status = {k: c["status"] for k, c in meta["cells"].items()}
        assert status == {
            "goal_at_start__forever_sleepy": "timed_out",
            "goal_at_start__dmp": "ok",
            "mirroring__forever_sleepy": "timed_out",
            "mirroring__dmp": "ok",
        }
        assert run_main(capsys, *argv, "--overwrite", "--allow-failed")[0] == 0


def test_jobs_are_capped_by_cells_and_cpus(tmp_path: Path, capsys) -> None:
    code, _, err = run_main(capsys, *run_args(tmp_path / "run", "--jobs", "1000"))
    assert code == 0
    assert "--jobs 1000 capped to " in err
    from dmpbench.engine.executors import LocalExecutor

    assert LocalExecutor(1000).workers_for(2) <= 2
    assert LocalExecutor(1000).workers_for(10**6) <= (os.cpu_count() or 1)


def test_check_of_a_variant_that_never_returns_is_stopped(tmp_path: Path, capsys) -> None:
    plug = sleepy_plugin(tmp_path, "check_sleepy", fit_sleep=3600.0)
    t0 = time.monotonic()
    code, out, _ = run_main(
        capsys, "check", "check_sleepy", "--plugin", str(plug), "--timeout", "1"
    )
    assert time.monotonic() - t0 < 30
    assert code == 1 and "did not finish within 1 s" in out


def test_a_report_only_directory_is_named_as_such(tmp_path: Path) -> None:
    """The committed results/ copies hold no cell records: refused, saying what they are."""
    root = Path(__file__).resolve().parents[1]
    copy = tmp_path / "paper"
    shutil.copytree(root / "results" / "paper", copy, ignore=shutil.ignore_patterns("figures"))
    with pytest.raises(DamagedRunError, match="no cell records, like the committed copies"):
        check_run(copy)


def test_a_cell_that_does_not_read_back_after_writing_stops_the_sweep(
    tmp_path: Path, capsys, monkeypatch
) -> None:
    """The driver reads every stored cell back as --resume will (a cut metric-row file here)."""
    import dataclasses

    from dmpbench.engine import sweep

    real = sweep.st.store_cell

    def cut(out, files):
        real(out, dataclasses.replace(files, rows=files.rows[:-2]))

    monkeypatch.setattr(sweep.st, "store_cell", cut)
    with pytest.raises(RuntimeError, match=r"did not read back after writing: .* checksum"):
        run_main(capsys, *run_args(tmp_path / "run"))
