"""Run-directory store: one NaN rule, scenarios restored from meta.json, typed runs; no pyplot."""

from __future__ import annotations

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


def test_nan_is_written_NaN_and_read_back_with_notes_as_text(tmp_path: Path) -> None:
    rows = [
        ("s", "v", "a", 1.5, ""),
        ("s", "v", "b", math.nan, "not applicable, needs x"),
        ("s", "v", "c", math.inf, "NA"),
        ("s", "v", "d", 0.1 + 0.2, "None"),
    ]
    text = store.rows_to_csv(rows)
    assert "s,v,b,NaN," in text and "s,v,d,0.30000000000000004,None" in text
    (tmp_path / "results.csv").write_text(text)
    df = store.read_results(tmp_path)
    assert df["value"].tolist()[0] == 1.5 and math.isnan(df["value"][1])
    assert df["value"][2] == math.inf and df["value"][3] == 0.1 + 0.2
    assert df["note"].tolist() == ["", "not applicable, needs x", "NA", "None"]  # never NaN


@pytest.mark.parametrize("text", ["NaN", "nan", "", "n/a"])
def test_the_na_texts_read_as_nan(tmp_path: Path, text: str) -> None:
    (tmp_path / "results.csv").write_text(f"scenario,variant,metric,value,note\ns,v,m,{text},\n")
    assert math.isnan(store.read_results(tmp_path)["value"][0])
    assert store.read_results(tmp_path)["note"][0] == ""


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
