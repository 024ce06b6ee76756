"""A report's committed files are the same bytes on every run; what changes goes to timings/."""

from __future__ import annotations

import csv
import io
import json
import shutil
import subprocess
from pathlib import Path

import pytest
from dmpbench.engine import store
from dmpbench.metrics.registry import is_timing
from dmpbench.reports import volatile
from dmpbench.reports.cli import main
from hypothesis import given
from hypothesis import strategies as hs

ROOT = Path(__file__).resolve().parents[1]
#: The committed reports written by ``build_report`` (``dmpbench reproduce --suite paper|pose``).
COMMITTED = [ROOT / "results" / "paper", ROOT / "results" / "pose"]


def _files(report: Path) -> dict[str, bytes]:
    """Every file of ``report`` outside its volatile directory, by relative path."""
    return {
        p.relative_to(report).as_posix(): p.read_bytes()
        for p in sorted(report.rglob("*"))
        if p.is_file() and p.relative_to(report).parts[0] != volatile.VOLATILE_DIR
    }


def test_two_runs_of_the_same_code_write_byte_identical_reports(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    reports = []
    for k in range(2):
        run, rep = tmp_path / f"run{k}", tmp_path / f"report{k}"
        args = ["--scenario", "mirroring", "--variant", "dmp", "--variant", "dmp_pp"]
        assert main(["run", *args, "--out", str(run), "--quiet"]) == 0
        assert main(["report", str(run), "--out", str(rep)]) == 0
        reports.append(rep)
    capsys.readouterr()
    first, second = (_files(r) for r in reports)
    assert first.keys() == second.keys() and "results.csv" in first
    assert [name for name in first if first[name] != second[name]] == []
    # ... while the timings and the run's circumstances, which differ, are kept apart
    vol = [r / volatile.VOLATILE_DIR for r in reports]
    runs = [json.loads((v / volatile.RUN_FILE).read_text()) for v in vol]
    assert runs[0]["runs"][-1]["id"] != runs[1]["runs"][-1]["id"]
    timing = store.read_results_file(vol[0] / store.RESULTS_FILE)
    assert len(timing) and timing["metric"].map(is_timing).all()
    assert (vol[0] / volatile.TABLES_DIR / "us_per_step.median.md").is_file()


@pytest.mark.parametrize("report", COMMITTED, ids=lambda p: p.name)
def test_committed_reports_hold_nothing_that_changes_on_every_run(report: Path) -> None:
    df = store.read_results_file(report / store.RESULTS_FILE)
    assert not df["metric"].map(is_timing).any(), "timing rows in the committed results.csv"
    tables = {p.name.split(".")[0] for p in (report / "tables").iterdir()}
    assert not {t for t in tables if is_timing(t)}, "timing tables committed"
    meta = json.loads((report / store.META_FILE).read_text())
    assert not set(volatile.RUN_KEYS) & set(meta)
    assert not set(volatile.RUN_CODE_KEYS) & set(meta["code"])
    assert all(not set(volatile.RUN_CELL_KEYS) & set(c) for c in meta["cells"].values())
    assert not (report / volatile.VOLATILE_DIR).exists() or _ignored(report)


def _ignored(report: Path) -> bool:
    path = (report / volatile.VOLATILE_DIR / volatile.RUN_FILE).relative_to(ROOT)
    done = subprocess.run(["git", "check-ignore", "-q", str(path)], cwd=ROOT, check=False)
    return done.returncode == 0


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="no git")
def test_the_volatile_directory_of_a_committed_report_is_ignored_by_git() -> None:
    for report in COMMITTED:
        assert _ignored(report), f"{report.name}/{volatile.VOLATILE_DIR}/ is not git-ignored"


_TEXT = hs.text(hs.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=8)


@given(
    hs.lists(
        hs.tuples(_TEXT, hs.sampled_from(["us_per_step.median", "goal_error.x", "dtw"]), _TEXT),
        max_size=6,
    )
)
def test_splitting_results_text_keeps_every_row_as_written(
    rows: list[tuple[str, str, str]],
) -> None:
    text = store.rows_to_csv((sc, "v", m, 1.5, note) for sc, m, note in rows)
    stable, timing = volatile.split_results_text(text)
    header = text.splitlines(keepends=True)[0]
    assert stable.startswith(header) and timing.startswith(header)
    body = text[len(header) :]
    kept = stable[len(header) :] + timing[len(header) :]
    assert sorted(kept.splitlines()) == sorted(body.splitlines())
    assert not any(is_timing(r[2]) for r in list(csv.reader(io.StringIO(stable)))[1:])


def test_split_meta_moves_the_run_and_keeps_the_rest() -> None:
    meta = {
        "code": {"package_version": "1", "sources": "abc", "git_commit": "f00", "git_dirty": False},
        "packages": {"numpy": "2"},
        "machine": {"cpu_count": 2},
        "started": "t0",
        "finished": "t1",
        "runs": [{"id": "x"}],
        "cells": {"a__b": {"status": "ok", "cell_wall_time": 1.5}},
    }
    stable, run = volatile.split_meta(meta)
    assert stable == {
        "code": {"package_version": "1", "sources": "abc"},
        "packages": {"numpy": "2"},
        "cells": {"a__b": {"status": "ok"}},
    }
    assert run["code"] == {"git_commit": "f00", "git_dirty": False}
    assert run["cells"] == {"a__b": {"cell_wall_time": 1.5}}
    assert {"machine", "started", "finished", "runs"} <= set(run)
