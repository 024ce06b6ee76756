"""Run-directory store: one NaN rule, scenarios restored from meta.json, typed runs; no pyplot."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dmpbench.engine import store
from dmpbench.engine.results import CellRecord, ResultRow, open_run
from dmpbench.engine.serial import scenario_from_dict, scenario_to_dict
from dmpbench.engine.sweep import run_sweep
from dmpbench.scenarios import scenario as registry
from dmpbench.scenarios.scenario import Scenario


def test_a_missing_value_is_written_as_its_state_and_read_back_as_nan(tmp_path: Path) -> None:
    rows = [
        ("s", "v", "a", 1.5, ""),
        ("s", "v", "b", store.NOT_APPLICABLE, "not applicable, needs x"),
        ("s", "v", "c", math.inf, "NA"),
        ("s", "v", "d", 0.1 + 0.2, "None"),
        ("s", "v", "e", store.NOT_REACHED, "still moving"),
        ("s", "v", "f", math.nan, store.NAN_NOTE),
    ]
    text = store.rows_to_csv(rows)
    assert text.startswith("scenario,variant,metric,value,note,state\n")
    assert "\ns,v,a,1.5,,\n" in text and "s,v,d,0.30000000000000004,None,\n" in text
    assert 's,v,b,NaN,"not applicable, needs x",n/a\n' in text
    assert "s,v,e,NaN,still moving,not reached\n" in text and "s,v,f,NaN,metric" in text
    (tmp_path / "results.csv").write_text(text)
    df = store.read_results(tmp_path)
    assert df["value"].tolist()[0] == 1.5 and df["value"][1:].isna().tolist() == [
        True, False, False, True, True
    ]  # fmt: skip
    assert df["value"][2] == math.inf and df["value"][3] == 0.1 + 0.2
    assert df["note"].tolist()[:4] == ["", "not applicable, needs x", "NA", "None"]  # never NaN
    assert df["state"].tolist() == ["", "n/a", "", "", "not reached", "undefined"]


def test_a_state_that_is_not_one_of_the_named_states_is_refused() -> None:
    with pytest.raises(ValueError, match="must be one of n/a, not reached"):
        store.format_value("broken")


def test_an_unknown_state_is_an_error(tmp_path: Path) -> None:
    header = "scenario,variant,metric,value,note,state"
    (tmp_path / "results.csv").write_text(f"{header}\ns,v,m,NaN,,x\n")
    with pytest.raises(ValueError, match="state 'x' is not one of n/a"):
        store.read_results(tmp_path)


@pytest.mark.parametrize(
    ("text", "note", "state"),
    [("NaN", "", "n/a"), ("nan", "x", "n/a"), ("", "", "n/a"), ("n/a", "", "n/a"),
     ("NaN", store.NAN_NOTE, "undefined"), ("failed", "", "failed"),
     ("timed out", "", "timed out"), ("not reached", "", "not reached")],
)  # fmt: skip
def test_the_na_texts_read_as_nan_with_their_state(
    tmp_path: Path, text: str, note: str, state: str
) -> None:
    """Old run directories (no state column) wrote NaN: it reads as n/a, or undefined."""
    if state in ("n/a", "undefined"):
        csv_text = f"scenario,variant,metric,value,note\ns,v,m,{text},{note}\n"
    else:
        csv_text = f"scenario,variant,metric,value,note,state\ns,v,m,NaN,{note},{text}\n"
    (tmp_path / "results.csv").write_text(csv_text)
    df = store.read_results(tmp_path)
    assert math.isnan(df["value"][0]) and df["note"][0] == note and df["state"][0] == state


def test_a_value_that_is_not_a_number_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "results.csv").write_text("scenario,variant,metric,value\ns,v,m,abc\n")
    with pytest.raises(ValueError, match="value 'abc' is not a number"):
        store.read_results(tmp_path)
    (tmp_path / "results.csv").write_text("scenario,variant,value\ns,v,1\n")
    with pytest.raises(ValueError, match="lacks the columns"):
        store.read_results(tmp_path)
    with pytest.raises(FileNotFoundError, match="not a dmpbench results directory"):
        store.read_results(tmp_path / "nothing")


def test_every_registered_paper_and_pose_scenario_round_trips_through_meta_json() -> None:
    for name in [*registry.suite("paper"), *registry.suite("pose")]:
        sc = registry.get(name)
        back = scenario_from_dict(scenario_to_dict(sc))
        assert scenario_to_dict(back) == scenario_to_dict(sc), name
        assert back.events == sc.events and back.stopping == sc.stopping
        np.testing.assert_array_equal(back.final_goal(), sc.final_goal())


def test_a_run_reads_into_typed_objects(tmp_path: Path) -> None:
    run_sweep(["dynamic_via_points"], ["dmp_pp", "dmp"], tmp_path, progress=False)
    run = open_run(tmp_path)
    assert run.variants == ["dmp_pp", "dmp"] and run.has("dynamic_via_points")
    sc = run.scenarios["dynamic_via_points"]
    assert isinstance(sc, Scenario) and sc.events == registry.get(sc.name).events
    rec = run.record("dynamic_via_points", "dmp_pp")
    assert isinstance(rec, CellRecord) and rec.status == "ok" and rec.code
    assert {p.when for p in rec.predicted_paths} == {"before", "after"}
    assert rec.predicted_paths[0].path.shape == (40, 2)
    tr = run.trajectory("dynamic_via_points", "dmp_pp")
    times = run.step_times("dynamic_via_points", "dmp_pp")
    assert tr is not None and times is not None and len(times) == len(tr) - 1
    assert run.status("dynamic_via_points", "dmp") == "not_applicable"
    assert run.trajectory("dynamic_via_points", "dmp") is None
    assert run.rows() == [] and isinstance(ResultRow("s", "v", "m", 1.0), ResultRow)
    with pytest.raises(FileNotFoundError, match=r"meta\.json"):
        open_run(tmp_path / "nothing")


def test_no_module_switches_the_matplotlib_backend_or_imports_pyplot() -> None:
    code = (
        "import sys, matplotlib; before = matplotlib.get_backend(); "
        "import dmpbench.reports.report, dmpbench.reports.lasa_report, "
        "dmpbench.reports.figures.pose, dmpbench.reports.figures.kinematic_limits; "
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'; "
        "assert matplotlib.get_backend() == before, matplotlib.get_backend()"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert res.returncode == 0, res.stderr


def _as_written_before_the_states(run: Path) -> None:
    """Rewrite ``run``'s cells as dmpbench wrote them before the ``state`` column."""
    for rows_path in sorted((run / store.CELLS_DIR).glob("*.csv")):
        lines = rows_path.read_text().splitlines(keepends=True)
        old = "".join(ln.rstrip("\n").rsplit(",", 1)[0] + "\n" for ln in lines)
        rows_path.write_text(old)
        record_path = rows_path.with_suffix(".json")
        record = json.loads(record_path.read_text())
        record["checks"]["rows_sha256"] = store.sha256_text(old)
        record["checks"]["record_sha256"] = store.record_sha256(record)
        record_path.write_text(json.dumps(record))
    keys = [p.stem for p in sorted((run / store.CELLS_DIR).glob("*.csv"))]
    store.assemble_results(run, keys)


def test_a_run_directory_written_before_the_states_still_loads(tmp_path: Path) -> None:
    from dmpbench.engine.integrity import check_run

    from tests._run_dirs import write_run

    run = write_run(tmp_path / "run", [("s", "v", "a", 1.5), ("s", "v", "b", math.nan, "why")])
    assert "state" in (run / store.RESULTS_FILE).read_text().splitlines()[0]
    _as_written_before_the_states(run)
    assert (run / store.RESULTS_FILE).read_text().splitlines() == [
        "scenario,variant,metric,value,note", "s,v,a,1.5,", "s,v,b,NaN,why"
    ]  # fmt: skip
    checked = check_run(run)  # not damaged
    assert checked.results["state"].tolist() == ["", "n/a"]
    assert [r.state for r in open_run(run).rows()] == ["", "n/a"]
