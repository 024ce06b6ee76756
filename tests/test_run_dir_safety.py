"""Issue #11: the run directory is owned, recognised, validated, and errors are messages.

Each test reproduces one failure of the issue on real files (and, for the
lock, with two real processes).
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from dmpbench.engine import store
from dmpbench.engine.integrity import DamagedRunError, check_run
from dmpbench.engine.sweep import run_sweep
from dmpbench.reports.cli import main

SCENARIOS = ["goal_at_start", "mirroring"]
VARIANTS = ["dmp"]

SLEEPY = '''
import os
import time
import numpy as np
from dmpbench.variants import Changes, Demo, State, Variant, register

RELEASE = {release!r}


class Sleepy(Variant):
    """Sleeps {fit_sleep} s in fit (less once RELEASE exists) and {step_sleep} s in every step."""

    name = "{name}"
    label = "Sleepy"

    def _fit(self, demo: Demo) -> None:
        if not RELEASE:
            time.sleep({fit_sleep})
            return
        end = time.monotonic() + {fit_sleep}
        while not os.path.exists(RELEASE) and time.monotonic() < end:
            time.sleep(0.02)

    def _start(self, y0, goal, duration) -> State:
        self._t, self._g = 0.0, goal
        z = np.zeros_like(y0)
        return State(0.0, 0.0, y0.copy(), z, z.copy())

    def _step(self, dt: float, changes: Changes) -> State:
        time.sleep({step_sleep})
        self._t += dt
        z = np.zeros_like(self._g)
        return State(self._t, min(self._t, 1.0), self._g.copy(), z, z.copy())


register(Sleepy)
'''


def _plugin(
    tmp_path: Path,
    name: str,
    fit_sleep: float = 0.0,
    step_sleep: float = 0.0,
    release: Path | None = None,
) -> Path:
    """A variant plug-in file whose fit sleeps ``fit_sleep`` s and each step ``step_sleep`` s.

    With ``release``, the fit ends as soon as that file exists (after ``fit_sleep`` s at
    the latest): the test decides when the run moves on, however slow the machine.
    """
    path = tmp_path / f"{name}.py"
    text = textwrap.dedent(SLEEPY).format(
        name=name, fit_sleep=fit_sleep, step_sleep=step_sleep, release=str(release or "")
    )
    path.write_text(text)
    return path


def _cli(*argv: str) -> list[str]:
    code = "import sys; from dmpbench.reports.cli import main; sys.exit(main())"
    return [sys.executable, "-c", code, *argv]


def _run_args(out: Path, *extra: str) -> list[str]:
    return [
        "run",
        "--scenario",
        *SCENARIOS,
        "--variant",
        *VARIANTS,
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]


def _main(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _files(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


# --------------------------------------------------------------------------- #
# one run owns a directory at a time
# --------------------------------------------------------------------------- #
def test_a_second_run_into_a_running_directory_is_refused(tmp_path: Path) -> None:
    # the first run stays in its fit until the second one has been refused (a fixed 4 s sleep
    # was not always long enough for the second interpreter to start on a loaded machine)
    release = tmp_path / "release"
    plug = _plugin(tmp_path, "lock_sleepy", fit_sleep=120.0, release=release)
    out = tmp_path / "run"
    first = subprocess.Popen(
        _cli(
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
            _cli(*_run_args(out, "--overwrite")), capture_output=True, text=True, timeout=120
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
    plug = _plugin(tmp_path, "stale_sleepy", fit_sleep=60.0)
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
    proc = subprocess.Popen(_cli(*argv), start_new_session=True, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not (out / "cells" / "goal_at_start__dmp.csv").exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / store.LOCK_FILE).exists()  # left behind, but no process holds it
    resumed = subprocess.run(_cli(*argv, "--resume"), capture_output=True, text=True, timeout=120)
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
    return _files(d)


def test_run_refuses_a_directory_that_is_not_a_run(tmp_path: Path, capsys) -> None:
    d = tmp_path / "mine"
    before = _foreign_dir(d)
    for extra in ((), ("--overwrite",), ("--resume",)):
        code, _, err = _main(capsys, *_run_args(d, *extra))
        assert code == 2 and err.startswith("dmpbench: error: ")
        assert "not a dmpbench run directory" in err
        assert _files(d) == before  # nothing deleted, nothing added


def test_run_out_empty_string_is_refused(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    before = _foreign_dir(tmp_path)
    code, _, err = _main(capsys, *_run_args(Path("")))
    assert code == 2 and "not a dmpbench run directory" in err
    assert _files(tmp_path) == before


def test_an_existing_run_needs_resume_or_overwrite(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert _main(capsys, *_run_args(out))[0] == 0
    assert (out / store.MARKER_FILE).is_file()
    (out / "notes.txt").write_text("mine")
    (out / "cells" / "README").write_text("mine too")
    before = _files(out)
    code, _, err = _main(capsys, *_run_args(out))
    assert code == 2 and "--resume" in err and "--overwrite" in err
    assert _files(out) == before
    assert _main(capsys, *_run_args(out, "--overwrite"))[0] == 0
    assert (out / "notes.txt").read_text() == "mine"  # not dmpbench's: kept
    assert (out / "cells" / "README").read_text() == "mine too"


def test_overwrite_deletes_only_the_files_its_manifest_lists(tmp_path: Path, capsys) -> None:
    """Before: files matching dmpbench's own name patterns were deleted, foreign or not."""
    out = tmp_path / "run"
    args = ["run", "--scenario", "goal_at_start", "mirroring", "--variant", "dmp", "dmp_pp"]
    assert _main(capsys, *args, "--out", str(out), "--quiet")[0] == 0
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
    code, _, err = _main(capsys, *args[:-1], "--out", str(out), "--quiet", "--overwrite")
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
    assert _main(capsys, *args, "--out", str(fresh))[0] == 0
    assert _main(capsys, *args, "--out", str(out))[0] == 0
    cells = out / "cells"
    cut = cells / "goal_at_start__dmp.csv"
    cut.write_bytes(cut.read_bytes()[: len(cut.read_bytes()) // 2])  # cut in half
    (cells / "mirroring__dmp.csv").write_text("c2NlbmFyaW8sdmFyaWFudA==\nZ2FyYmFnZQ==\n")
    (cells / "close_endpoints__dmp_pp.json").write_text("[]")
    traj = store.trajectory_path(out, "mirroring", "dmp_pp")
    traj.write_text(traj.read_text().replace("1", "2", 1))  # an edited trajectory
    code, _, err = _main(capsys, *args, "--out", str(out), "--resume")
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


# --------------------------------------------------------------------------- #
# report validates results.csv against the run's record
# --------------------------------------------------------------------------- #
@pytest.fixture(scope="module")
def small_run(tmp_path_factory) -> Path:
    from dmpbench.metrics.registry import evaluate

    out = tmp_path_factory.mktemp("small") / "run"
    run_sweep(SCENARIOS, ["dmp", "dmp_pp"], out, evaluate=evaluate, progress=False)
    return out


def _copy_run(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


def _damaged(capsys, run: Path, tmp_path: Path, file: str) -> str:
    """Assert that report (with and without --allow-missing) and compare (both ways, with
    --fail-on-regression) refuse ``run`` with exit 2 naming ``file``; return the message."""
    good = run.parent / "good"
    rep = tmp_path / "rep"
    for argv in (
        ("report", str(run), "--out", str(rep)),
        ("report", str(run), "--out", str(rep), "--allow-missing"),
        ("compare", str(good), str(run), "--fail-on-regression"),
        ("compare", str(run), str(good), "--fail-on-regression"),
        ("compare", str(run), str(run)),
    ):
        code, _, err = _main(capsys, *argv)
        assert code == 2, (argv, err)
        assert err.startswith("dmpbench: error: ") and "Traceback" not in err
        assert str(run / file) in err or f"{run}: {file}" in err, (argv, err)
        assert "damaged" in err or "not found" in err, err
    assert not (rep / "index.md").exists()
    return err


@pytest.fixture
def copies(tmp_path: Path, small_run: Path) -> tuple[Path, Path]:
    """A valid copy (``good``) and one to damage (``run``) of the small run."""
    return _copy_run(small_run, tmp_path / "good"), _copy_run(small_run, tmp_path / "run")


def test_the_copies_of_the_small_run_are_accepted(copies, tmp_path: Path, capsys) -> None:
    good, run = copies
    assert _main(capsys, "compare", str(good), str(run), "--fail-on-regression")[0] == 0
    assert _main(capsys, "report", str(run), "--out", str(tmp_path / "rep"))[0] == 0


def test_a_results_csv_cut_mid_number_is_refused(copies, tmp_path: Path, capsys) -> None:
    """Before: compare read the cut ``4.94096e-06`` as ``4.94`` and exited 0."""
    _, run = copies
    text = (run / "results.csv").read_text()
    lines = text.splitlines(keepends=True)
    i = next(i for i in range(len(lines) - 1, 0, -1) if len(lines[i].split(",")[3]) > 3)
    value = lines[i].split(",")[3]
    start = len("".join(lines[:i])) + lines[i].index("," + value + ",") + 1
    (run / "results.csv").write_text(text[: start + len(value) // 2])  # a number cut short
    err = _damaged(capsys, run, tmp_path, "results.csv")
    assert "cut or edited" in err and repr(value) in err


@pytest.mark.parametrize("keep", [0.0, 0.5])
def test_a_results_csv_with_rows_missing_is_refused(
    copies, tmp_path: Path, capsys, keep: float
) -> None:
    """Before: a header-only results.csv as the old run compared as all rows 'added' (exit 0
    with --fail-on-regression); half of it was reported with --allow-missing."""
    _, run = copies
    lines = (run / "results.csv").read_text().splitlines(keepends=True)
    (run / "results.csv").write_text("".join(lines[: max(1, int(len(lines) * keep))]))
    err = _damaged(capsys, run, tmp_path, "results.csv")
    assert "metric rows are in results.csv" in err


def test_a_value_edited_in_results_csv_is_refused(copies, tmp_path: Path, capsys) -> None:
    """Before: report printed the edited value without looking at the cells' checksums."""
    _, run = copies
    lines = (run / "results.csv").read_text().splitlines()
    i, fields = next(
        (i, ln.split(",")) for i, ln in enumerate(lines[1:], 1) if ln.split(",")[3] != "NaN"
    )
    was, fields[3] = fields[3], "12345.0"
    lines[i] = ",".join(fields)
    (run / "results.csv").write_text("\n".join(lines) + "\n")
    err = _damaged(capsys, run, tmp_path, "results.csv")
    assert f"value '12345.0' differs from {was!r}" in err


def test_a_non_number_and_a_repeated_row_are_refused(copies, tmp_path: Path, capsys) -> None:
    _, run = copies
    text = (run / "results.csv").read_text().splitlines()
    fields = text[1].split(",")
    fields[3] = "notanumber"
    (run / "results.csv").write_text("\n".join([text[0], ",".join(fields), *text[2:]]) + "\n")
    assert "'notanumber'" in _damaged(capsys, run, tmp_path, "results.csv")
    (run / "results.csv").write_text("\n".join([*text, text[1]]) + "\n")
    assert "repeated or added rows" in _damaged(capsys, run, tmp_path, "results.csv")


@pytest.mark.parametrize("how", ["missing", "garbage", "list"])
def test_a_missing_or_unreadable_meta_json_is_refused(
    copies, tmp_path: Path, capsys, how: str
) -> None:
    """Before: compare did not read meta.json at all and exited 0."""
    _, run = copies
    meta = run / "meta.json"
    if how == "missing":
        meta.unlink()
    else:
        meta.write_text("{not json" if how == "garbage" else "[]")
    _damaged(capsys, run, tmp_path, "meta.json")


def test_a_missing_trajectory_is_refused(copies, tmp_path: Path, capsys) -> None:
    _, run = copies
    store.trajectory_path(run, "mirroring", "dmp").unlink()
    err = _damaged(capsys, run, tmp_path, "trajectories/mirroring/dmp.csv")
    assert "is missing" in err


@pytest.mark.parametrize(
    ("field", "edit"),
    [
        ("n_states", lambda rec: rec.update(n_states=rec["n_states"] + 1)),
        ("params.n_kernels", lambda rec: rec["params"].update(n_kernels=7)),
        ("status", lambda rec: rec.update(status="not_applicable")),
        ("note", lambda rec: rec.update(note="edited")),
    ],
)
def test_an_edited_cell_record_is_refused_everywhere(
    copies, tmp_path: Path, capsys, field: str, edit
) -> None:
    """Before: ``--resume`` kept the edited record and copied it into meta.json; report and
    compare read it."""
    _, run = copies
    key = "mirroring__dmp_pp"
    path = run / "cells" / f"{key}.json"
    rec = json.loads(path.read_text())
    truth = json.loads(path.read_text())
    edit(rec)
    path.write_text(json.dumps(rec, indent=1))
    err = _damaged(capsys, run, tmp_path, f"cells/{key}.json")
    assert "a field of the record was edited" in err
    # --resume does not keep it: recomputed, named, and meta.json holds what was computed
    from dmpbench.metrics.registry import evaluate

    run_sweep(SCENARIOS, ["dmp", "dmp_pp"], run, resume=True, evaluate=evaluate, progress=False)
    err = capsys.readouterr().err
    assert f"cell {key} is invalid (cells/{key}.json does not match its checksum" in err
    cell = json.loads((run / "meta.json").read_text())["cells"][key]
    assert cell["n_states"] == truth["n_states"] and cell["params"] == truth["params"]
    assert cell["status"] == truth["status"] and cell["note"] == truth["note"]
    assert _main(capsys, "report", str(run), "--out", str(tmp_path / "rep2"))[0] == 0


def test_an_edited_meta_json_cell_is_refused(copies, tmp_path: Path, capsys) -> None:
    _, run = copies
    meta = json.loads((run / "meta.json").read_text())
    meta["cells"]["mirroring__dmp"]["status"] = "failed"
    (run / "meta.json").write_text(json.dumps(meta))
    err = _damaged(capsys, run, tmp_path, "meta.json")
    assert "status is 'failed', but cells/mirroring__dmp.json records 'ok'" in err


# --------------------------------------------------------------------------- #
# compare's gate
# --------------------------------------------------------------------------- #
def test_compare_gate_fails_on_removed_cells(tmp_path: Path, small_run: Path, capsys) -> None:
    from tests._run_dirs import write_run

    rows = store.read_results(small_run)
    fewer = write_run(
        tmp_path / "fewer", [tuple(r) for r in rows[rows.variant == "dmp"].itertuples(index=False)]
    )
    code, _, err = _main(capsys, "compare", str(small_run), str(fewer), "--fail-on-regression")
    assert code == 1 and "missing from the new one" in err
    argv = ("compare", str(small_run), str(fewer), "--fail-on-regression", "--allow-removed")
    assert _main(capsys, *argv)[0] == 0
    assert _main(capsys, "compare", str(small_run), str(small_run), "--fail-on-regression")[0] == 0


def test_compare_gate_fails_when_there_is_nothing_to_compare(tmp_path: Path, capsys) -> None:
    from tests._run_dirs import write_run

    a, b = write_run(tmp_path / "a", []), write_run(tmp_path / "b", [])
    code, _, err = _main(capsys, "compare", str(a), str(b), "--fail-on-regression")
    assert code == 1 and "no rows to compare" in err


# --------------------------------------------------------------------------- #
# errors are messages
# --------------------------------------------------------------------------- #
def test_out_naming_a_file_is_a_message(tmp_path: Path, capsys) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = _main(capsys, *_run_args(f))
    assert code == 2 and err.startswith("dmpbench: error: ") and "Traceback" not in err
    assert f.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_out_is_a_message(tmp_path: Path, capsys) -> None:
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        code, _, err = _main(capsys, *_run_args(d))
    finally:
        d.chmod(0o700)
    assert code == 2 and err.startswith("dmpbench: error: ")


def test_full_disk_is_a_message_and_keeps_the_run(tmp_path: Path, capsys, monkeypatch) -> None:
    out = tmp_path / "run"
    assert _main(capsys, *_run_args(out))[0] == 0
    (out / "cells" / "mirroring__dmp.csv").unlink()  # one cell to recompute
    before = _files(out)

    def full(path, text, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(Path, "write_text", full)  # every text file the store writes
    code, _, err = _main(capsys, *_run_args(out, "--resume"))
    assert code == 2 and err.startswith("dmpbench: error: ") and "No space left" in err
    after = _files(out)
    after.pop(store.LOCK_FILE, None), before.pop(store.LOCK_FILE, None)
    for name in set(after) - set(before):  # only the recomputed cell's own files are new
        assert "mirroring/dmp" in name, name
    assert {k: v for k, v in after.items() if k in before} == before
    assert not list(out.rglob("*.tmp"))


def test_compare_markdown_into_a_missing_folder(tmp_path: Path, small_run: Path, capsys) -> None:
    md = tmp_path / "no" / "such" / "cmp.md"
    code, _, err = _main(capsys, "compare", str(small_run), str(small_run), "--markdown", str(md))
    assert code == 2 and err.startswith("dmpbench: error: ") and "does not exist" in err


# --------------------------------------------------------------------------- #
# failed cells, time limits, worker cap
# --------------------------------------------------------------------------- #
def test_a_cell_that_never_returns_is_stopped(tmp_path: Path, capsys) -> None:
    plug = _plugin(tmp_path, "forever_sleepy", step_sleep=3600.0)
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
        code, _, err = _main(capsys, *argv)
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
        assert _main(capsys, *argv, "--overwrite", "--allow-failed")[0] == 0


def test_jobs_are_capped_by_cells_and_cpus(tmp_path: Path, capsys) -> None:
    code, _, err = _main(capsys, *_run_args(tmp_path / "run", "--jobs", "1000"))
    assert code == 0
    assert "--jobs 1000 capped to " in err
    from dmpbench.engine.executors import LocalExecutor

    assert LocalExecutor(1000).workers_for(2) <= 2
    assert LocalExecutor(1000).workers_for(10**6) <= (os.cpu_count() or 1)


def test_check_of_a_variant_that_never_returns_is_stopped(tmp_path: Path, capsys) -> None:
    plug = _plugin(tmp_path, "check_sleepy", fit_sleep=3600.0)
    t0 = time.monotonic()
    code, out, _ = _main(capsys, "check", "check_sleepy", "--plugin", str(plug), "--timeout", "1")
    assert time.monotonic() - t0 < 30
    assert code == 1 and "did not finish within 1 s" in out


def test_a_report_only_directory_is_named_as_such(tmp_path: Path) -> None:
    """The committed results/ copies hold no cell records: refused, saying what they are."""
    root = Path(__file__).resolve().parents[1]
    copy = tmp_path / "paper"
    shutil.copytree(root / "results" / "paper", copy, ignore=shutil.ignore_patterns("figures"))
    with pytest.raises(DamagedRunError, match="no cell records, like the committed copies"):
        check_run(copy)
