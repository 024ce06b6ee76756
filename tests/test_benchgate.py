"""The timing gate: calibrated ratios, thresholds, reporting, and a real slowed-down run."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GATE_SCRIPT = ROOT / "tests" / "benchmarks" / "gate.py"


def _load_gate():
    """``tests/benchmarks/gate.py`` by path: a development tool, not part of the package."""
    spec = importlib.util.spec_from_file_location("_dmpbench_bench_gate", GATE_SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


benchgate = _load_gate()
DEFAULT_THRESHOLD = benchgate.DEFAULT_THRESHOLD
benchmark_key = benchgate.benchmark_key
compare = benchgate.compare
gate = benchgate.gate
load_medians = benchgate.load_medians
main = benchgate.main
CALIBRATION_FILE = ROOT / "tests" / "benchmarks" / "test_bench_calibration.py"
CAL = "test_bench_calibration"


def write_run(path: Path, medians: dict[str, float], local: dict[str, float] | None = None) -> Path:
    """A minimal pytest-benchmark JSON with the given medians and local calibrations [s]."""
    benches = [
        {
            "name": name,
            "fullname": f"tests/benchmarks/test_bench_{'calibration' if name == CAL else 'x'}.py"
            f"::{name}",
            "extra_info": {"calibration": local[name]} if local and name in local else {},
            "stats": {"median": m, "min": m, "mean": m, "rounds": 5},
        }
        for name, m in medians.items()
    ]
    path.write_text(json.dumps({"machine_info": {}, "benchmarks": benches}))
    return path


BASE = {CAL: 0.010, "test_a": 0.020, "test_b": 0.001}


def test_a_uniformly_slower_machine_passes(tmp_path: Path) -> None:
    base = write_run(tmp_path / "base.json", BASE)
    slow = write_run(tmp_path / "slow.json", {k: 2.5 * v for k, v in BASE.items()})
    result = gate(slow, base)
    assert result.passed
    assert [r.status for r in result.rows] == ["ok", "ok"]
    assert all(r.change == pytest.approx(1.0) for r in result.rows)
    assert "machine factor 2.50" in result.format()


def test_one_benchmark_three_times_slower_fails(tmp_path: Path, capsys) -> None:
    base = write_run(tmp_path / "base.json", BASE)
    cur = write_run(tmp_path / "cur.json", {**BASE, "test_b": 0.003})
    assert main([str(cur), "--baseline", str(base)]) == 1
    out = capsys.readouterr().out
    row = next(ln for ln in out.splitlines() if ln.startswith("test_bench_x.py::test_b"))
    assert row.split() == ["test_bench_x.py::test_b", "0.1", "0.3", "3.00x", "run", "REGRESSION"]
    assert "FAILED, 1 benchmark(s)" in out


@pytest.mark.parametrize(
    ("factor", "threshold", "status"),
    [(1.49, 1.5, "ok"), (1.51, 1.5, "REGRESSION"), (1.9, 2.0, "ok"), (0.5, 1.5, "faster")],
)
def test_threshold(tmp_path: Path, factor: float, threshold: float, status: str) -> None:
    base = write_run(tmp_path / "base.json", BASE)
    cur = write_run(tmp_path / "cur.json", {**BASE, "test_a": BASE["test_a"] * factor})
    row = next(r for r in gate(cur, base, threshold=threshold).rows if r.name.endswith("test_a"))
    assert row.status == status
    assert row.change == pytest.approx(factor)


def test_local_calibration_follows_load_that_comes_and_goes(tmp_path: Path) -> None:
    # test_a ran while the machine was 3x busier: its local calibration saw it, the run's not.
    local = {CAL: 0.010, "test_a": 0.010, "test_b": 0.010}
    base = write_run(tmp_path / "base.json", BASE, local)
    busy = write_run(tmp_path / "busy.json", {**BASE, "test_a": 0.060}, {**local, "test_a": 0.030})
    result = gate(busy, base)
    assert result.passed, result.format()
    row = next(r for r in result.rows if r.name.endswith("test_a"))
    assert (row.calibration, row.change) == ("local", pytest.approx(1.0))
    # a real 3x slow-down under the same local calibration still fails
    slow = write_run(tmp_path / "slow.json", {**BASE, "test_a": 0.060}, local)
    assert [r.name for r in gate(slow, base).regressions] == ["test_bench_x.py::test_a"]
    # without a local calibration in one run, the run's calibration benchmark is used
    plain = write_run(tmp_path / "plain.json", BASE)
    assert {r.calibration for r in gate(plain, base).rows} == {"run"}


def test_a_regression_must_show_in_every_run(tmp_path: Path, capsys) -> None:
    base = write_run(tmp_path / "base.json", BASE)
    burst = write_run(tmp_path / "burst.json", {**BASE, "test_a": 0.06})  # noise: 3x once
    calm = write_run(tmp_path / "calm.json", {**BASE, "test_a": 0.021})
    real = write_run(tmp_path / "real.json", {**BASE, "test_b": 0.004})  # 4x, in both runs
    real2 = write_run(tmp_path / "real2.json", {**BASE, "test_b": 0.0035, "test_a": 0.06})
    assert not gate(burst, base).passed
    confirmed = gate([burst, calm], base)
    assert confirmed.passed, confirmed.format()
    row = next(r for r in confirmed.rows if r.name.endswith("test_a"))
    assert row.change == pytest.approx(1.05)
    assert "2 runs: each benchmark shows its smallest change" in confirmed.format()
    both = gate([real, real2], base)
    assert [(r.name, round(r.change or 0, 2)) for r in both.regressions] == [
        ("test_bench_x.py::test_b", 3.5)
    ]
    # the command line takes several runs too
    assert main([str(burst), str(calm), "--baseline", str(base)]) == 0
    assert main([str(real), str(real2), "--baseline", str(base)]) == 1
    capsys.readouterr()
    with pytest.raises(ValueError, match="at least one"):
        gate([], base)


def test_baseline_from_three_runs_takes_each_benchmarks_median_run(tmp_path: Path) -> None:
    local = {"test_a": 0.010, "test_b": 0.010}
    runs = [
        write_run(tmp_path / "r1.json", {**BASE, "test_a": 0.010}, local),  # lucky-fast test_a
        write_run(tmp_path / "r2.json", {**BASE, "test_b": 0.002}, local),  # noisy-slow test_b
        write_run(tmp_path / "r3.json", {CAL: 0.012, "test_a": 0.021, "test_b": 0.0011}, local),
    ]
    merged = benchgate.merge_runs(runs)
    assert merged["dmpbench_merged"]["runs"] == 3
    out = tmp_path / "baseline.json"
    out.write_text(json.dumps(merged))
    assert load_medians(out) == {
        f"test_bench_calibration.py::{CAL}": 0.010,
        "test_bench_x.py::test_a": 0.020,
        "test_bench_x.py::test_b": 0.0011,
    }
    # the command line writes the same file and does not gate
    cli_out = tmp_path / "cli.json"
    assert main([*map(str, runs), "--merge-into", str(cli_out)]) == 0
    assert load_medians(cli_out) == load_medians(out)
    with pytest.raises(ValueError, match="at least one"):
        benchgate.merge_runs([])
    assert main([str(write_run(tmp_path / "nocal.json", {"test_a": 1.0})), "--merge-into",
                 str(cli_out)]) == 2  # fmt: skip


def test_new_benchmarks_pass_and_missing_ones_fail_unless_allowed(tmp_path: Path) -> None:
    base = write_run(tmp_path / "base.json", BASE)
    cur = write_run(tmp_path / "cur.json", {CAL: 0.01, "test_a": 0.02, "test_new": 0.5})
    result = gate(cur, base)
    status = {r.name.partition("::")[2]: r.status for r in result.rows}
    assert status == {"test_a": "ok", "test_b": "missing", "test_new": "new"}
    assert not result.passed  # a deleted or renamed benchmark cannot drop out of CI silently
    text = result.format()
    assert "new: not in the baseline" in text and "missing: in the baseline" in text
    assert "1 benchmark(s) of the baseline missing from this run" in text
    assert gate(cur, base, allow_missing=True).passed
    assert main([str(cur), "--baseline", str(base)]) == 1
    assert main([str(cur), "--baseline", str(base), "--allow-missing"]) == 0
    # only new benchmarks: passes (refresh the baseline to gate them)
    more = write_run(tmp_path / "more.json", {**BASE, "test_new": 0.5})
    assert gate(more, base).passed
    # measured in a confirming run: not missing
    assert gate([cur, write_run(tmp_path / "all.json", BASE)], base).passed


def test_bad_inputs_exit_2(tmp_path: Path, capsys) -> None:
    base = write_run(tmp_path / "base.json", BASE)
    no_cal = write_run(tmp_path / "nocal.json", {"test_a": 0.02})
    assert main([str(no_cal), "--baseline", str(base)]) == 2
    assert "calibration benchmark 'test_bench_calibration'" in capsys.readouterr().err
    (tmp_path / "junk.json").write_text("{not json")
    assert main([str(tmp_path / "junk.json"), "--baseline", str(base)]) == 2
    assert main([str(tmp_path / "absent.json"), "--baseline", str(base)]) == 2
    (tmp_path / "empty.json").write_text(json.dumps({"benchmarks": []}))
    with pytest.raises(ValueError, match="no benchmarks"):
        load_medians(tmp_path / "empty.json")
    with pytest.raises(ValueError, match="threshold"):
        compare(BASE, BASE, CAL, threshold=1.0)


def test_benchmark_keys_do_not_depend_on_the_directory() -> None:
    assert (
        benchmark_key("tests/benchmarks/test_bench_x.py::test_a[p]") == "test_bench_x.py::test_a[p]"
    )
    assert benchmark_key("test_bench_x.py::test_a") == "test_bench_x.py::test_a"
    assert benchmark_key("C:\\w\\tests\\test_bench_x.py::t") == "test_bench_x.py::t"


def test_the_gate_is_a_script_of_the_repository_not_a_dmpbench_command(tmp_path: Path) -> None:
    import dmpbench.reports
    from dmpbench.reports.cli import commands

    assert "bench-gate" not in {c.name for c in commands()}
    assert not (Path(dmpbench.reports.__file__).parent / "benchgate.py").exists()
    base = write_run(tmp_path / "base.json", BASE)
    cur = write_run(tmp_path / "cur.json", {**BASE, "test_a": 0.1})
    # as `make bench-gate` runs it: a plain script, from any directory, standard library only
    for run, code in ((base, 0), (cur, 1)):
        proc = subprocess.run(
            [sys.executable, "-I", str(GATE_SCRIPT), str(run), "--baseline", str(base)],
            cwd=tmp_path, capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert proc.returncode == code, proc.stdout + proc.stderr
    assert "bench-gate: FAILED, 1 benchmark(s)" in proc.stdout
    # the default baseline is the committed one, whatever the working directory
    assert benchgate.DEFAULT_BASELINE == ROOT / "tests" / "benchmarks" / "baseline.json"


def test_committed_baseline_is_usable() -> None:
    medians = load_medians(ROOT / benchgate.DEFAULT_BASELINE)
    benchgate.find_calibration(medians, CAL, "baseline")
    assert "test_bench_cell.py::test_bench_cell_dynamic_via_points_dmp_pp" in medians


# --------------------------------------------------------------------------- #
# a real run: the gate passes on unchanged code and fails on an injected slowdown
# --------------------------------------------------------------------------- #
PROBE = '''
import os
import time

import numpy as np

from dmpbench import variants
from dmpbench.variants import Demo

SLEEP = float(os.environ.get("BENCHGATE_PROBE_SLEEP", "0"))


class MaybeSlowDMP(variants.ClassicalDMP):
    """The classical DMP, with an optional sleep injected into every step."""

    name = "probe_dmp"

    def _step(self, dt, changes):
        if SLEEP:
            time.sleep(SLEEP)
        return super()._step(dt, changes)


t = np.linspace(0.0, 1.0, 101)
DEMO = Demo(t, np.column_stack([t**2, np.sin(t)]))


def test_bench_probe_rollout(benchmark):
    v = MaybeSlowDMP().fit(DEMO)
    benchmark(v.rollout, [0.0, 0.0], [1.2, 0.5], 1.0, 0.02)
'''


def _bench_run(tmp_path: Path, name: str, sleep: float) -> Path:
    out = tmp_path / f"{name}.json"
    # an independent pytest run, not a pytest-xdist worker (pytest-benchmark would disable
    # itself on seeing PYTEST_XDIST_WORKER, inherited when this suite runs under xdist)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_XDIST_")}
    env["BENCHGATE_PROBE_SLEEP"] = str(sleep)
    cmd = [sys.executable, "-m", "pytest", str(tmp_path), "-q",
           "-p", "no:cacheprovider", "--benchmark-only", "--benchmark-min-rounds=15",
           "--benchmark-max-time=0.2", f"--benchmark-json={out}"]  # fmt: skip
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out


def test_gate_passes_unchanged_code_and_fails_an_injected_slowdown(tmp_path: Path) -> None:
    # the real calibration benchmark and conftest (local calibration) next to a probe
    shutil.copy(CALIBRATION_FILE, tmp_path)
    shutil.copy(CALIBRATION_FILE.with_name("conftest.py"), tmp_path)
    (tmp_path / "test_bench_probe.py").write_text(textwrap.dedent(PROBE))
    baseline = _bench_run(tmp_path, "baseline", 0.0)
    unchanged = _bench_run(tmp_path, "unchanged", 0.0)
    # 50 steps: ~1-3 ms of work; 50 x 10 ms of sleep makes the rollout ~150-500x slower.  The
    # sleep does not slow down with the machine's load, the calibration does: with 2 ms (~35x
    # on the 2-core machine) a run next to a busy pytest-xdist worker once measured 8.8x.
    slowed = _bench_run(tmp_path, "slowed", 1e-2)

    # As `make bench-gate` does on noisy shared machines: a failing run is measured again and
    # only a regression in every run fails (CI once saw an unchanged probe at 1.54x).
    runs = [unchanged]
    while not (ok := gate(runs, baseline)).passed and len(runs) < 3:
        runs.append(_bench_run(tmp_path, f"unchanged-{len(runs) + 1}", 0.0))
    print(ok.format())
    assert ok.passed, ok.format()
    assert [(r.name, r.calibration) for r in ok.rows] == [
        ("test_bench_probe.py::test_bench_probe_rollout", "local")
    ]
    for threshold in (DEFAULT_THRESHOLD, 4.0):
        result = gate(slowed, baseline, threshold=threshold)
        assert not result.passed, result.format()
        (row,) = result.regressions
        assert row.name == "test_bench_probe.py::test_bench_probe_rollout"
        assert row.change is not None and row.change > 10.0
