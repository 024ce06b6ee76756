"""``meta.json`` keeps the history of interrupted, resumed and overwritten runs.

Each sweep appends an entry at its start (status ``running``) and closes it at
its end; a killed sweep stays on record (``tests/test_resume_kill.py`` kills a
real one with SIGKILL), and readers say when the last sweep did not finish.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from dmpbench.engine import provenance
from dmpbench.engine.results import open_run
from dmpbench.engine.sweep import run_sweep
from dmpbench.reports.cli import main
from dmpbench.scenarios.scenario import CellResult

SCENARIOS = ["goal_at_start", "mirroring"]
CODE_STATE = provenance.code_state()


@pytest.fixture(autouse=True)
def _pinned_code_state(monkeypatch: pytest.MonkeyPatch) -> None:
    """Others may edit the sources during the session: these tests are about the history."""
    monkeypatch.setattr(provenance, "code_state", lambda: CODE_STATE)


def _metrics(cell: CellResult) -> list[tuple[str, float, str]]:
    return [("n", float(len(cell.trajectory)) if cell.trajectory is not None else 0.0, "")]


def _stopped_after(n: int):
    calls = {"n": 0}

    def evaluate(cell: CellResult) -> list[tuple[str, float, str]]:
        calls["n"] += 1
        if calls["n"] > n:
            raise KeyboardInterrupt  # Ctrl-C in the middle of the sweep
        return _metrics(cell)

    return evaluate


def _runs(out: Path) -> list[dict]:
    return json.loads((out / "meta.json").read_text())["runs"]


def test_a_stopped_run_is_recorded_and_its_resume_appends(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(SCENARIOS, ["dmp", "dmp_pp"], out, evaluate=_stopped_after(1), progress=False)
    (entry,) = _runs(out)
    assert entry["status"] == "interrupted" and entry["error"] == "KeyboardInterrupt: "
    assert entry["finished"] and entry["cells"]["computed"] == 1 and entry["cells"]["total"] == 4
    assert entry["package_version"] == provenance.package_version()
    assert entry["code"] == CODE_STATE.id and isinstance(entry["pid"], int)
    run_sweep(SCENARIOS, ["dmp", "dmp_pp"], out, resume=True, evaluate=_metrics, progress=False)
    runs = _runs(out)
    assert runs[0] == entry  # kept as it was
    assert (runs[1]["mode"], runs[1]["status"]) == ("resume", "finished")
    assert runs[1]["cells"] == {"total": 4, "computed": 3, "reused": 1, "failed": 0, "invalid": 0}
    meta = json.loads((out / "meta.json").read_text())
    assert meta["started"] == entry["started"] and meta["finished"] == runs[1]["finished"]
    # every cell names the run that wrote it
    cells = {p.stem: json.loads(p.read_text())["run"] for p in (out / "cells").glob("*.json")}
    assert sorted(cells.values()) == sorted([entry["id"]] + [runs[1]["id"]] * 3)


def test_overwrite_keeps_the_history(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    argv = ["run", "--scenario", *SCENARIOS, "--variant", "dmp", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    assert main([*argv, "--overwrite"]) == 0
    runs = _runs(out)
    assert [(r["mode"], r["status"]) for r in runs] == [("fresh", "finished")] + [
        ("overwrite", "finished")
    ]
    assert runs[1]["argv"] == ["dmpbench", *argv, "--overwrite"]
    assert runs[1]["cells"]["computed"] == 2 and runs[1]["cells"]["reused"] == 0
    meta = json.loads((out / "meta.json").read_text())
    assert meta["started"] == runs[1]["started"]  # the cells now there began with the overwrite
    assert [r["status"] for r in open_run(out).history] == ["finished", "finished"]


def test_an_old_run_directory_without_history_reads_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    run_sweep(SCENARIOS, ["dmp"], out, evaluate=_metrics, progress=False)
    meta = json.loads((out / "meta.json").read_text())
    old = {k: meta["runs"][0][k] for k in ("started", "finished", "executor", "jobs", "resume")}
    meta["runs"] = [{**old, "computed_cells": ["goal_at_start__dmp", "mirroring__dmp"]}]
    (out / "meta.json").write_text(json.dumps(meta))  # as dmpbench 0.2 wrote it
    run = open_run(out)
    assert run.history[0]["status"] == "finished" and run.unfinished is None
    run_sweep(SCENARIOS, ["dmp"], out, resume=True, evaluate=_metrics, progress=False)
    runs = _runs(out)
    assert runs[0]["started"] == old["started"] and "status" not in runs[0]
    assert (runs[1]["mode"], runs[1]["status"]) == ("resume", "finished")
    # and with no runs at all
    del meta["runs"]
    (out / "meta.json").write_text(json.dumps(meta))
    assert open_run(out).history == []


def test_an_unreadable_history_is_said_and_restarts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    run_sweep(SCENARIOS, ["dmp"], out, evaluate=_metrics, progress=False)
    (out / "meta.json").write_text("{not json")
    capsys.readouterr()
    run_sweep(SCENARIOS, ["dmp"], out, resume=True, evaluate=_metrics, progress=False)
    assert "meta.json: it is not readable JSON" in capsys.readouterr().err
    assert [r["mode"] for r in _runs(out)] == ["resume"]


def test_report_says_when_the_last_run_did_not_finish(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, rep = tmp_path / "run", tmp_path / "report"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(SCENARIOS, ["dmp"], out, evaluate=_stopped_after(1), progress=False)
    assert main(["report", str(out), "--out", str(rep)]) == 2
    err = capsys.readouterr().err
    assert "has no results.csv yet" in err and "was interrupted" in err and "--resume" in err
    run_sweep(SCENARIOS, ["dmp"], out, resume=True, evaluate=_metrics, progress=False)
    assert main(["report", str(out), "--out", str(rep)]) == 0
    # an interrupted resume leaves the earlier run's files: reported only with --allow-missing
    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            SCENARIOS, ["dmp", "dmp_pp"], out, resume=True, evaluate=_stopped_after(0),
            progress=False,
        )  # fmt: skip
    capsys.readouterr()
    assert main(["report", str(out), "--out", str(rep)]) == 2
    assert "was interrupted" in capsys.readouterr().err
    assert main(["report", str(out), "--out", str(rep), "--allow-missing"]) == 0
    assert "was interrupted" in (rep / "index.md").read_text()
