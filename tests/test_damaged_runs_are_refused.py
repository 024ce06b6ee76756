"""Reports and comparisons refuse a damaged run directory, naming the damaged file."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from dmpbench.engine import store
from dmpbench.engine.sweep import run_sweep

from tests._sleepy_runs import (
    SCENARIOS,
    run_main,
)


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
        code, _, err = run_main(capsys, *argv)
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
    assert run_main(capsys, "compare", str(good), str(run), "--fail-on-regression")[0] == 0
    assert run_main(capsys, "report", str(run), "--out", str(tmp_path / "rep"))[0] == 0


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
    assert run_main(capsys, "report", str(run), "--out", str(tmp_path / "rep2"))[0] == 0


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
    code, _, err = run_main(capsys, "compare", str(small_run), str(fewer), "--fail-on-regression")
    assert code == 1 and "missing from the new one" in err
    argv = ("compare", str(small_run), str(fewer), "--fail-on-regression", "--allow-removed")
    assert run_main(capsys, *argv)[0] == 0
    assert (
        run_main(capsys, "compare", str(small_run), str(small_run), "--fail-on-regression")[0] == 0
    )


def test_compare_gate_fails_when_there_is_nothing_to_compare(tmp_path: Path, capsys) -> None:
    from tests._run_dirs import write_run

    a, b = write_run(tmp_path / "a", []), write_run(tmp_path / "b", [])
    code, _, err = run_main(capsys, "compare", str(a), str(b), "--fail-on-regression")
    assert code == 1 and "no rows to compare" in err


def test_compare_markdown_into_a_missing_folder(tmp_path: Path, small_run: Path, capsys) -> None:
    md = tmp_path / "no" / "such" / "cmp.md"
    code, _, err = run_main(
        capsys, "compare", str(small_run), str(small_run), "--markdown", str(md)
    )
    assert code == 2 and err.startswith("dmpbench: error: ") and "does not exist" in err
