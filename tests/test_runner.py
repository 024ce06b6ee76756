"""The cell runner and the sweep: event application, statuses, output contract, resume, jobs."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from dmpbench.engine import provenance
from dmpbench.engine.cell import run_cell
from dmpbench.engine.ownership import record_files
from dmpbench.engine.store import read_trajectory, trajectory_columns, write_trajectory
from dmpbench.engine.sweep import run_sweep
from dmpbench.metrics.registry import evaluate as evaluate_metrics
from dmpbench.reports.report import compare_results
from dmpbench.scenarios import scenario as sc
from dmpbench.scenarios.scenario import CellResult
from dmpbench.variants.interface import Changes, Demo, State, Variant

from dmpbench import variants

#: The code state of this test session: the resume tests below are about cell definitions
#: and metric lists, so they pin it (others may edit the working tree during a long run);
#: tests/test_resume_code.py changes the code for real in a copy of the package.
CODE_STATE = provenance.code_state()


@pytest.fixture(autouse=True)
def _pinned_code_state(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(provenance, "code_state", lambda: CODE_STATE)


def _simple_metrics(cell: CellResult) -> list[tuple[str, float, str]]:
    """A deterministic evaluator: final position error and sample count."""
    if cell.status != "ok":
        return [("final_error", math.nan, cell.note), ("n", math.nan, cell.note)]
    err = float(np.linalg.norm(cell.trajectory.y[-1] - cell.scenario.final_goal()))
    return [("final_error", err, ""), ("n", float(len(cell.trajectory)), "")]


class _Boom(Variant):
    """A variant that fails in the middle of a run."""

    name = "_test_boom"
    label = "boom"
    capabilities = frozenset({"online_goal"})

    def _fit(self, demo: Demo) -> None:
        self._n = demo.n_dof

    def _start(self, y0, goal, duration) -> State:
        self._t = 0.0
        return State(0.0, 0.0, y0, np.zeros_like(y0), np.zeros_like(y0))

    def _step(self, dt: float, changes: Changes) -> State:
        self._t += dt
        if self._t > 0.1:
            raise RuntimeError("exploded on purpose")
        z = np.zeros(self._n)
        return State(self._t, self._t, z, z, z)


@pytest.fixture
def boom_variant():
    variants.register(_Boom)
    yield _Boom.name
    variants.unregister(_Boom.name)


@pytest.mark.parametrize("variant", ["dmp", "dmp_pp"])
def test_cell_without_events_equals_rollout(variant):
    s = sc.get("close_endpoints")
    cell = run_cell(s, variant)
    assert cell.status == "ok", cell.note
    demo = s.load_demo()
    ref = variants.create(variant).fit(demo).rollout(demo.y0, s.goal, demo.duration, s.dt)
    np.testing.assert_array_equal(cell.trajectory.y, ref.y)
    np.testing.assert_array_equal(cell.trajectory.t, ref.t)
    assert cell.step_times.shape == (len(ref) - 1,)
    assert np.all(cell.step_times >= 0)


def test_fixed_duration_cell_ends_exactly_at_T():
    s = sc.get("displaced_target_a")  # FIXED_DURATION for every variant
    for v in ("dmp", "dmp_pp"):
        cell = run_cell(s, v)
        assert cell.trajectory.t[-1] == pytest.approx(5.055, abs=1e-9)
        assert cell.info["converged"] is True


def test_events_fire_at_the_spec_steps_and_dmp_pp_records_extras():
    cell = run_cell(sc.get("dynamic_via_points"), "dmp_pp")
    assert cell.status == "ok", cell.note
    fired = cell.info["events_fired"]
    assert [f["step"] for f in fired] == [0, 451, 751]
    assert fired[0]["events"] == ["via_points:obstacle", "via_points:target"]
    assert fired[2]["events"] == ["goal", "via_points:target"]
    # predicted paths before/after every event, 40 samples each (Fig. 3)
    snaps = cell.info["predicted_paths"]
    assert [(p["t"], p["when"]) for p in snaps] == [
        (0.0, "before"),
        (0.0, "after"),
        (1.804, "before"),
        (1.804, "after"),
        (3.004, "before"),
        (3.004, "after"),
    ]
    assert all(np.shape(p["path"]) == (40, 2) for p in snaps)
    phases = cell.info["via_point_phases"][-1]["phases"]
    assert set(phases) == {"obstacle", "target"}
    assert all(np.all(np.diff(p) >= 0) for p in phases.values())
    # the goal change reached the variant: the run converges at the displaced box
    np.testing.assert_allclose(cell.trajectory.y[-1], [1.15, 0.10], atol=1e-3)


def test_missing_capability_is_not_applicable():
    cell = run_cell(sc.get("dynamic_via_points"), "dmp")
    assert cell.status == "not_applicable"
    assert "via_points" in cell.note and cell.trajectory is None


def test_exception_in_cell_is_recorded_not_raised(boom_variant):
    cell = run_cell(sc.get("goal_at_start"), boom_variant)
    assert cell.status == "failed"
    assert "RuntimeError: exploded on purpose" in cell.note
    assert "Traceback" in cell.info["traceback"]


def test_unknown_variant_raises():
    with pytest.raises(ValueError, match="unknown variant"):
        run_cell(sc.get("goal_at_start"), "no_such_variant")


def test_resume_retries_failed_cells_and_keeps_finished_ones(tmp_path, boom_variant):
    """A failed (or timed-out) cell is not a result: ``--resume`` computes it again."""
    vs = ["dmp", boom_variant]
    run_sweep(["goal_at_start"], vs, tmp_path, progress=False)
    recs = run_sweep(["goal_at_start"], vs, tmp_path, resume=True, progress=False)
    assert {r["variant"]: r["status"] for r in recs} == {"dmp": "ok", boom_variant: "failed"}
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["runs"][-1]["computed_cells"] == [f"goal_at_start__{boom_variant}"]


def test_sweep_output_contract(tmp_path, boom_variant):
    scs = ["goal_at_start", "dynamic_via_points"]
    vs = ["dmp", "dmp_pp", boom_variant]
    recs = run_sweep(scs, vs, tmp_path, evaluate=_simple_metrics, progress=False)
    assert [(r["scenario"], r["variant"]) for r in recs] == [(s, v) for s in scs for v in vs]
    status = {(r["scenario"], r["variant"]): r["status"] for r in recs}
    assert status[("dynamic_via_points", "dmp")] == "not_applicable"
    assert status[("goal_at_start", boom_variant)] == "failed"
    assert status[("dynamic_via_points", "dmp_pp")] == "ok"

    text = (tmp_path / "results.csv").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("dynamic_via_points,dmp,final"))
    assert line.startswith("dynamic_via_points,dmp,final_error,NaN,needs capability via_points")
    assert line.endswith(",n/a")
    assert f"\ngoal_at_start,{boom_variant},final_error,NaN," in text
    df = pd.read_csv(tmp_path / "results.csv", keep_default_na=False, na_values={"value": ["NaN"]})
    assert list(df.columns) == ["scenario", "variant", "metric", "value", "note", "state"]
    assert set(df.state[df.variant == boom_variant]) == {"failed", "n/a"}
    assert (df.state[df.value.isna()] != "").all() and (df.state[df.value.notna()] == "").all()
    assert df.value.dtype == float and len(df) == 2 * len(scs) * len(vs)
    na = df[(df.scenario == "dynamic_via_points") & (df.variant == "dmp")]
    assert na.value.isna().all() and na.note.str.contains("via_points").all()
    assert df.note[df.value.isna()].str.len().gt(0).all()  # every NaN has a note

    # trajectories: the contract's t, y_i, dy_i, ddy_i by position, then the phase s
    path = tmp_path / "trajectories" / "dynamic_via_points" / "dmp_pp.csv"
    header = path.read_text().splitlines()[0].split(",")
    assert header == ["t", "y_0", "y_1", "dy_0", "dy_1", "ddy_0", "ddy_1", "s"]
    assert header == trajectory_columns(2)
    traj = read_trajectory(path)
    live = run_cell(sc.get("dynamic_via_points"), "dmp_pp").trajectory
    for attr in ("t", "s", "y", "dy", "ddy"):
        np.testing.assert_array_equal(getattr(traj, attr), getattr(live, attr))
    times = np.load(tmp_path / "step_times" / "dynamic_via_points" / "dmp_pp.npy")
    assert times.shape == (len(traj) - 1,) and np.all(times >= 0)
    assert not (tmp_path / "trajectories" / "dynamic_via_points" / "dmp.csv").exists()

    meta = json.loads((tmp_path / "meta.json").read_text())
    for key in ("code", "packages", "machine", "started", "finished", "scenarios", "cells"):
        assert key in meta
    assert meta["machine"]["cpu_count"] >= 1
    assert meta["code"]["package_version"]
    assert "numpy" in meta["packages"]
    cell = meta["cells"]["dynamic_via_points__dmp_pp"]
    assert cell["params"]["stiffness"] == 300.0 and cell["params"]["n_kernels"] == 25
    assert meta["scenarios"]["dynamic_via_points"]["dt"] == 0.004
    assert not list(tmp_path.rglob("*.tmp"))


class _Interrupt(BaseException):
    """Simulates the process being killed (not an Exception: the sweep cannot swallow it)."""


def _dying_after(n: int):
    calls = {"n": 0}

    def evaluate(cell: CellResult):
        calls["n"] += 1
        if calls["n"] > n:
            raise _Interrupt
        return _simple_metrics(cell)

    return evaluate


def _counting():
    seen: list[str] = []

    def evaluate(cell: CellResult):
        seen.append(f"{cell.scenario.name}__{cell.variant}")
        return _simple_metrics(cell)

    return evaluate, seen


def test_resume_after_interruption_loses_nothing(tmp_path):
    scs = ["close_endpoints", "goal_at_start", "mirroring"]
    vs = ["dmp", "dmp_pp"]
    out = tmp_path / "run"
    with pytest.raises(_Interrupt):
        run_sweep(scs, vs, out, evaluate=_dying_after(3), progress=False)
    finished = sorted(p.stem for p in (out / "cells").glob("*.csv"))
    assert finished == sorted(
        ["close_endpoints__dmp", "close_endpoints__dmp_pp", "goal_at_start__dmp"]
    )
    # a torn write of a cell's file: the sweep lists a file in its manifest before writing it
    record_files(out, [out / "cells" / "mirroring__dmp.csv"])
    (out / "cells" / ".mirroring__dmp.csv.123.tmp").write_text("partial")
    mtimes = {p.name: p.stat().st_mtime_ns for p in (out / "cells").glob("*.csv")}

    evaluate, seen = _counting()
    run_sweep(scs, vs, out, resume=True, evaluate=evaluate, progress=False)
    assert sorted(seen) == ["goal_at_start__dmp_pp", "mirroring__dmp", "mirroring__dmp_pp"]
    for name, m in mtimes.items():  # finished cells were not rewritten
        assert (out / "cells" / name).stat().st_mtime_ns == m
    assert not list(out.rglob("*.tmp"))  # the torn write is gone

    fresh = tmp_path / "fresh"
    run_sweep(scs, vs, fresh, evaluate=_simple_metrics, progress=False)
    assert (out / "results.csv").read_text() == (fresh / "results.csv").read_text()
    meta = json.loads((out / "meta.json").read_text())
    # the interrupted run is on record, with the cells it finished, then the resume
    runs = meta["runs"]
    assert [(r["mode"], r["status"]) for r in runs] == [
        ("fresh", "interrupted"),
        ("resume", "finished"),
    ]
    assert sorted(runs[0]["computed_cells"]) == finished
    assert runs[0]["error"].startswith("_Interrupt") and runs[0]["finished"]
    assert sorted(runs[1]["computed_cells"]) == sorted(seen)
    assert runs[1]["cells"] == {"total": 6, "computed": 3, "reused": 3, "failed": 0, "invalid": 0}


def test_resume_recomputes_cells_whose_definition_changed(tmp_path):
    base = sc.get("goal_at_start")
    run_sweep([base], ["dmp"], tmp_path, evaluate=_simple_metrics, progress=False)
    changed = sc.Scenario(**{**base.__dict__, "goal": (0.1,)})
    evaluate, seen = _counting()
    run_sweep([changed], ["dmp"], tmp_path, resume=True, evaluate=evaluate, progress=False)
    assert seen == ["goal_at_start__dmp"]


def _sweep_metrics(out, names, **kw):
    """A sweep evaluating the named registry metrics (as ``dmpbench run`` does)."""
    from functools import partial

    evaluate = partial(evaluate_metrics, names=list(names))
    return run_sweep(
        ["goal_at_start", "mirroring"],
        ["dmp"],
        out,
        evaluate=evaluate,
        metric_names=names,
        progress=False,
        **kw,
    )


def test_resume_refuses_another_metric_list(tmp_path):
    _sweep_metrics(tmp_path, ["goal_error", "motion_extent"])
    before = (tmp_path / "results.csv").read_text()
    rec = json.loads((tmp_path / "cells" / "goal_at_start__dmp.json").read_text())
    assert rec["metrics"] == ["goal_error", "motion_extent"] and rec["package_version"]
    with pytest.raises(ValueError, match="another metric list") as exc:
        _sweep_metrics(tmp_path, ["goal_error", "path_length_ratio"], resume=True)
    msg = str(exc.value)
    assert "not evaluated now: motion_extent; new: path_length_ratio" in msg
    assert str(tmp_path) in msg and "goal_at_start__dmp" in msg
    assert (tmp_path / "results.csv").read_text() == before  # nothing was touched
    with pytest.raises(ValueError, match=r"another order \[goal_error, motion_extent\]"):
        _sweep_metrics(tmp_path, ["motion_extent", "goal_error"], resume=True)
    # the same list resumes; without resume another list starts over
    _sweep_metrics(tmp_path, ["goal_error", "motion_extent"], resume=True)
    assert (tmp_path / "results.csv").read_text() == before
    _sweep_metrics(tmp_path, ["goal_error"])
    metrics = set(pd.read_csv(tmp_path / "results.csv").metric)
    assert "goal_error.position" in metrics and not any("motion" in m for m in metrics)


def test_resume_refuses_another_dmpbench_version(tmp_path, monkeypatch):
    _sweep_metrics(tmp_path, ["goal_error"])
    installed = provenance.package_version()
    monkeypatch.setattr(provenance, "package_version", lambda: "999.0")
    with pytest.raises(ValueError, match=f"with dmpbench {installed} but this is 999.0"):
        _sweep_metrics(tmp_path, ["goal_error"], resume=True)


def test_resume_recomputes_records_without_run_settings(tmp_path):
    _sweep_metrics(tmp_path, ["goal_error"])
    path = tmp_path / "cells" / "mirroring__dmp.json"
    rec = json.loads(path.read_text())
    del rec["metrics"], rec["package_version"]  # written before these were stored,
    rec["fingerprint"] = "0123456789abcdef"  # with a hash that did not cover them
    path.write_text(json.dumps(rec))
    # the record no longer matches its checksum: recomputed, never trusted
    _sweep_metrics(tmp_path, ["goal_error"], resume=True)
    again = json.loads(path.read_text())
    assert again["metrics"] == ["goal_error"] and again["package_version"]


def test_metric_names_need_an_evaluator(tmp_path):
    with pytest.raises(ValueError, match="without an evaluate"):
        run_sweep(["goal_at_start"], ["dmp"], tmp_path, metric_names=["goal_error"])
    with pytest.raises(ValueError, match="metric_names"):
        run_sweep(
            ["goal_at_start"], ["dmp"], tmp_path, evaluate=evaluate_metrics, metric_names="ab"
        )


def test_read_trajectory_selects_columns_by_name(tmp_path):
    traj = run_cell(sc.get("mirroring"), "dmp").trajectory
    path = tmp_path / "a.csv"
    write_trajectory(path, traj)
    header, *rows = path.read_text().splitlines()
    names = header.split(",")
    order = [names.index(c) for c in ["s", "ddy_0", "t", "dy_0", "y_0"]]  # shuffled
    path.write_text(
        "\n".join(",".join(line.split(",")[i] for i in order) for line in [header, *rows]) + "\n"
    )
    back = read_trajectory(path)
    for attr in ("t", "s", "y", "dy", "ddy"):
        np.testing.assert_array_equal(getattr(back, attr), getattr(traj, attr))
    path.write_text("t,y_0,dy_0,s\n0,1,2,3\n")
    with pytest.raises(ValueError, match="ddy_0"):
        read_trajectory(path)


def test_without_resume_earlier_cells_are_discarded(tmp_path):
    run_sweep(["goal_at_start"], ["dmp"], tmp_path, evaluate=_simple_metrics, progress=False)
    run_sweep(["mirroring"], ["dmp"], tmp_path, evaluate=_simple_metrics, progress=False)
    assert sorted(p.stem for p in (tmp_path / "cells").glob("*.csv")) == ["mirroring__dmp"]
    assert not (tmp_path / "trajectories" / "goal_at_start").exists()


def test_jobs_2_equals_jobs_1(tmp_path):
    scs = ["close_endpoints", "displaced_target_c", "dynamic_via_points"]
    vs = ["dmp", "dmp_pp"]
    one, two = tmp_path / "one", tmp_path / "two"
    run_sweep(scs, vs, one, jobs=1, evaluate=evaluate_metrics, progress=False)
    run_sweep(scs, vs, two, jobs=2, evaluate=evaluate_metrics, progress=False)
    a = pd.read_csv(one / "results.csv", keep_default_na=False, na_values={"value": ["NaN"]})
    b = pd.read_csv(two / "results.csv", keep_default_na=False, na_values={"value": ["NaN"]})
    assert list(a[["scenario", "variant", "metric"]].itertuples(index=False)) == list(
        b[["scenario", "variant", "metric"]].itertuples(index=False)
    )
    assert compare_results(a, b, rtol=0.0, atol=0.0) == []
    for f in sorted((one / "trajectories").rglob("*.csv")):
        assert f.read_bytes() == (two / f.relative_to(one)).read_bytes()


@pytest.mark.parametrize("jobs", [0, -2, 1.5])
def test_bad_jobs(tmp_path, jobs):
    with pytest.raises(ValueError, match="jobs"):
        run_sweep(["goal_at_start"], ["dmp"], tmp_path, jobs=jobs, progress=False)


def test_unknown_names_fail_before_running(tmp_path):
    with pytest.raises(ValueError, match="unknown scenario"):
        run_sweep(["nope"], ["dmp"], tmp_path, progress=False)
    with pytest.raises(ValueError, match="unknown variant"):
        run_sweep(["goal_at_start"], ["nope"], tmp_path, progress=False)
    assert not (tmp_path / "cells").exists()


def test_finite_state_check_agrees_with_numpy_on_every_entry() -> None:
    from dmpbench.engine.cell import _finite

    ok = np.array([1.0, -2.0])
    assert _finite(ok, ok)
    assert not _finite(np.array([1.0, np.nan]), ok)
    assert not _finite(ok, np.array([np.inf, 0.0]))
    assert not _finite(np.array([np.inf, -np.inf]), ok)  # a sum of NaN
    big = np.array([1e308, 1e308])
    assert _finite(big, big)  # huge, but finite
    assert _finite([1.0, 2.0], [0.0, 0.0])  # a plug-in's lists
    assert not _finite([1.0, float("nan")], [0.0, 0.0])
