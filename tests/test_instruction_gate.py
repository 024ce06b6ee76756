"""The instruction-count gate (``dmpbench bench``): parsing, thresholds, plug-in, end to end.

The end-to-end tests run a tiny project's benchmarks under valgrind's callgrind, as a
plug-in author's CI would: an unchanged run passes with 0 % change, a planted slowdown
of 5 % of one benchmark's instructions fails and is blamed on that benchmark alone, and
a baseline from another environment is re-measured from its commit in a worktree.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dmpbench.bench import callgrind, config, environment, gate
from dmpbench.bench.cli import EXIT_CANNOT_COMPARE, EXIT_OK, EXIT_REGRESSION

ROOT = Path(__file__).resolve().parents[1]
HAVE_VALGRIND = shutil.which("valgrind") is not None and shutil.which("cc") is not None
# .ci/run installs valgrind and gcc; a machine without them cannot count, and says so
needs_valgrind = pytest.mark.skipif(
    not HAVE_VALGRIND, reason="valgrind or a C compiler (cc) is not installed"
)

DUMP = """\
# callgrind format
version: 1
creator: callgrind-3.19.0
pid: 4242
cmd:  python
part: 1

desc: I1 cache:
desc: Timerange: Basic block 0 - 100
desc: Trigger: Client Request: dmpbench:2:test_x.py::test_a

positions: line
events: Ir
summary: 1500
ob=(1) /usr/lib/libpython3.11.so
fl=(1) ceval.c
fn=(1) _PyEval_EvalFrameDefault
10 700
cob=(2) /usr/lib/libm.so
cfl=(2) exp.c
cfn=(2) exp
calls=3 0
10 300
ob=(2)
fl=(2)
fn=(2)
0 300
ob=(3) ???
fl=(3) ???
fn=(3) 0x000000000c2f6a40
0 150
fn=(4) 0x000000000c2f7000
0 50
"""


def test_a_dump_gives_its_label_total_and_exclusive_costs(tmp_path: Path) -> None:
    path = tmp_path / "callgrind.out.4242.1"
    path.write_text(DUMP)
    dump = callgrind.read_dump(path)
    assert dump.label == "dmpbench:2:test_x.py::test_a"
    assert dump.total == 1500
    # the 300 after `calls=` is exp's inclusive cost inside the caller, not the caller's own
    assert dump.functions["libpython3.11.so:_PyEval_EvalFrameDefault"] == 700
    assert dump.functions["libm.so:exp"] == 300  # compressed name (2) resolved from cfn=
    assert dump.functions[callgrind.UNSYMBOLIZED] == 200  # addresses summed under one name


def test_a_file_that_is_not_a_dump_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "callgrind.out.1"
    path.write_text("events: Dr\nsummary: 3\n")
    with pytest.raises(ValueError, match="not a callgrind dump"):
        callgrind.read_dump(path)


def test_two_dumps_with_one_label_are_refused(tmp_path: Path) -> None:
    (tmp_path / "callgrind.out.1.1").write_text(DUMP)
    (tmp_path / "callgrind.out.1.2").write_text(DUMP)
    with pytest.raises(ValueError, match="two dumps"):
        callgrind.read_dumps(tmp_path)


def _counts(values: dict[str, float], functions: dict[str, dict[str, float]] | None = None):
    return {
        "benchmarks": {
            k: {"instructions": v, "functions": (functions or {}).get(k, {})}
            for k, v in values.items()
        }
    }


CFG = config.BenchConfig(root=ROOT, fail=0.05, report=0.01, fail_per_benchmark={"t::c": 0.10})


def test_thresholds_fail_at_five_percent_and_list_every_change_of_one_percent() -> None:
    base = _counts({"t::a": 1000, "t::b": 1000, "t::c": 1000, "t::d": 1000, "t::e": 1000})
    now = _counts({"t::a": 1050, "t::b": 1049, "t::c": 1090, "t::d": 1005, "t::e": 980})
    rows = {r.key: r for r in gate.compare(base, now, CFG)}
    assert rows["t::a"].status == "FAIL"  # +5.0 % fails
    assert rows["t::b"].status == "changed"  # +4.9 % is listed, passes
    assert rows["t::c"].status == "changed"  # its own threshold: 10 %
    assert rows["t::d"].status == "ok"  # +0.5 %: below the reporting threshold
    assert rows["t::e"].status == "changed"  # faster by 2 %: listed, passes
    assert [r.key for r in rows.values() if r.failed] == ["t::a"]


def test_a_missing_benchmark_fails_and_a_new_one_passes() -> None:
    rows = {r.key: r for r in gate.compare(_counts({"t::a": 1}), _counts({"t::b": 1}), CFG)}
    assert rows["t::a"].status == "MISSING" and rows["t::a"].failed
    assert rows["t::b"].status == "new" and not rows["t::b"].failed
    allowed = gate.compare(_counts({"t::a": 1}), _counts({}), CFG, allow_missing=True)
    assert not allowed[0].failed


def test_the_blame_lists_the_functions_that_grew_most() -> None:
    base = _counts({"t::a": 1000}, {"t::a": {"f": 600.0, "g": 400.0}})
    now = _counts({"t::a": 1100}, {"t::a": {"f": 610.0, "g": 390.0, "h": 100.0}})
    assert gate.blame("t::a", base, now) == [("h", 100.0), ("f", 10.0)]
    text = gate.verdict(gate.compare(base, now, CFG), base, now, CFG)
    assert "FAIL t::a: 1,000 -> 1,100 instructions per call (+10.00%" in text
    assert "1 failed" in text and "+100  h" in text


def test_environment_differences_name_the_package_and_both_versions() -> None:
    a = {"python": "cpython 3.11.7", "packages": {"numpy": "2.3.1", "numba": "0.61"}}
    b = {"python": "cpython 3.11.7", "packages": {"numpy": "2.3.2", "numba": "0.61"}}
    assert environment.differences(a, b) == ["packages.numpy: '2.3.1' (baseline) vs '2.3.2' (now)"]
    assert environment.differences(a, a) == []


def test_settings_refuse_unknown_keys_and_bad_thresholds(tmp_path: Path) -> None:
    (tmp_path / "pyproject.toml").write_text("[tool.dmpbench.bench]\nfial = 0.05\n")
    with pytest.raises(ValueError, match=r"unknown .* keys \['fial'\]"):
        config.load(tmp_path)
    (tmp_path / "pyproject.toml").write_text("[tool.dmpbench.bench]\nfail = 0.01\nreport = 0.02\n")
    with pytest.raises(ValueError, match="report <= fail"):
        config.load(tmp_path)
    (tmp_path / "pyproject.toml").write_text('[tool.dmpbench.bench]\npaths = "tests"\n')
    with pytest.raises(ValueError, match="paths must be a list"):
        config.load(tmp_path)


def test_this_repository_gates_every_benchmark_file() -> None:
    cfg = config.load(ROOT)
    assert cfg.paths == ("tests/benchmarks",) and cfg.fail == 0.05 and cfg.report == 0.01
    baseline = json.loads(cfg.baseline_path.read_text())
    files = {k.partition("::")[0] for k in baseline["benchmarks"]}
    on_disk = {p.name for p in (ROOT / "tests" / "benchmarks").glob("test_bench_*.py")}
    assert files == on_disk - {"test_bench_commands.py"}  # the whole commands: wall clock only
    assert baseline["commit"] and not baseline["dirty"]
    assert {"numpy", "numba", "llvmlite", "movement-primitives", "pydmps"} <= set(
        baseline["environment"]["packages"]
    )


# --------------------------------------------------------------------------- #
# the pytest plug-in and the whole command, on a tiny project
# --------------------------------------------------------------------------- #
#: The tiny project's benchmarks.  ``work`` allocates nothing in its timed calls (its
#: integers stay below 256, CPython's cached small ints; ``repeat`` yields one object).
#: A loop that made a new int per iteration (``total += i * i``) counted 1.154 % more in
#: the worktree of the same commit in two ``make test`` sessions, never alone: the
#: likeliest cause is the allocator, whose state there depends on the process's
#: environment and paths; that is not what these tests are about.
BENCH = """\
from itertools import repeat


def work(n):
    total = 0
    for _ in repeat(None, n):
        total = ((total + 3) & 127) ^ 85
    return total


def expected(n):
    total = 0
    for _ in range(n):
        total = ((total + 3) & 127) ^ 85
    return total


def test_bench_work(benchmark):
    assert benchmark(work, {n}) == expected({n})


def test_bench_other(benchmark):
    benchmark.pedantic(work, args=(2000,), rounds=50, iterations=2)
"""


def _project(tmp_path: Path, n: int = 4000) -> Path:
    project = tmp_path / "project"
    (project / "benchmarks").mkdir(parents=True)
    (project / "pyproject.toml").write_text(
        textwrap.dedent("""\
            [tool.dmpbench.bench]
            paths = ["benchmarks"]
            baseline = "benchmarks/instructions.json"
            calls = 3
            packages = ["pytest"]
            """)
    )
    (project / "benchmarks" / "test_bench_work.py").write_text(BENCH.format(n=n))
    return project


def _git(project: Path, *args: str) -> None:
    who = {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t"}
    env = {**os.environ, **who, "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}
    subprocess.run(["git", *args], cwd=project, env=env, check=True, capture_output=True)


def _bench(project: Path, *args: str, warm: bool = False) -> subprocess.CompletedProcess[str]:
    """``dmpbench bench ARGS`` on ``project`` (the tiny project compiles nothing: no warm-up)."""
    cmd = [sys.executable, "-m", "dmpbench.reports.cli", "bench", "--project", str(project), *args]
    if not warm and args[0] in ("count", "gate", "baseline"):
        cmd.append("--no-warm")
    env = dict(os.environ)
    if not warm:  # the tiny project (in tmp) compiles nothing: its caches stay in tmp
        env["XDG_CACHE_HOME"] = str(project.parent / "cache")
    return subprocess.run(cmd, capture_output=True, text=True, check=False, env=env)


PYTEST = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider"]
PYTEST += ["-p", "dmpbench.bench.pytest_plugin"]


def test_the_plugin_counts_nothing_outside_valgrind_unless_told(tmp_path: Path) -> None:
    project = _project(tmp_path)
    out = tmp_path / "records.json"
    base = [*PYTEST, "-p", "no:benchmark", "--instructions-out", str(out), "benchmarks"]
    refused = subprocess.run(base, cwd=project, capture_output=True, text=True)
    assert refused.returncode != 0 and "counts under valgrind only" in refused.stderr
    native = subprocess.run([*base, "--instructions-native"], cwd=project, capture_output=True)
    assert native.returncode == 0, native.stdout
    records = json.loads(out.read_text())["benchmarks"]
    assert records["test_bench_work.py::test_bench_work"]["calls"] == 10  # the default
    assert records["test_bench_work.py::test_bench_other"]["calls"] == 2  # pedantic: iterations


def test_the_plugin_needs_pytest_benchmark_blocked(tmp_path: Path) -> None:
    project = _project(tmp_path)
    out = str(tmp_path / "r.json")
    cmd = [*PYTEST, "--instructions-out", out, "--instructions-native", "benchmarks"]
    proc = subprocess.run(cmd, cwd=project, capture_output=True, text=True)
    assert proc.returncode != 0 and "-p no:benchmark" in proc.stderr


@needs_valgrind
@pytest.mark.slow
def test_unchanged_code_passes_and_a_five_percent_slowdown_fails_on_its_benchmark(
    tmp_path: Path,
) -> None:
    project = _project(tmp_path)
    _git(project, "init", "-q")
    _git(project, "add", ".")
    _git(project, "commit", "-q", "-m", "benchmarks")
    made = _bench(project, "baseline")
    assert made.returncode == EXIT_OK, made.stdout + made.stderr
    baseline = json.loads((project / "benchmarks" / "instructions.json").read_text())
    per_call = baseline["benchmarks"]["test_bench_work.py::test_bench_work"]["instructions"]
    assert per_call > 4000 * 10  # a loop iteration is tens of instructions

    same = _bench(project, "gate", "--out", str(tmp_path / "same.json"))
    assert same.returncode == EXIT_OK, same.stdout
    assert "0 failed, 0 changed by 1% or more" in same.stdout
    again = json.loads((tmp_path / "same.json").read_text())["benchmarks"]
    for key, b in baseline["benchmarks"].items():  # deterministic to far below 1 %
        assert abs(again[key]["instructions"] / b["instructions"] - 1) < 1e-3, key

    # 5.25 % more iterations in one benchmark's timed call: caught, and only there
    (project / "benchmarks" / "test_bench_work.py").write_text(BENCH.format(n=4210))
    slow = _bench(project, "gate", "--out", str(tmp_path / "slow.json"))
    assert slow.returncode == EXIT_REGRESSION, slow.stdout
    assert "FAIL test_bench_work.py::test_bench_work" in slow.stdout
    assert "FAIL test_bench_work.py::test_bench_other" not in slow.stdout
    counts = json.loads((tmp_path / "slow.json").read_text())["benchmarks"]
    change = counts["test_bench_work.py::test_bench_work"]["instructions"] / per_call - 1
    assert 0.05 <= change < 0.055  # 5.25 % more loop iterations, the call's fixed cost aside
    other = "test_bench_work.py::test_bench_other"
    unchanged = counts[other]["instructions"] / baseline["benchmarks"][other]["instructions"]
    assert abs(unchanged - 1) < 1e-3


@needs_valgrind
@pytest.mark.slow
def test_another_environment_measures_the_baseline_commit_in_a_worktree(tmp_path: Path) -> None:
    project = _project(tmp_path)
    _git(project, "init", "-q")
    _git(project, "add", ".")
    _git(project, "commit", "-q", "-m", "benchmarks")
    assert _bench(project, "baseline").returncode == EXIT_OK
    path = project / "benchmarks" / "instructions.json"
    data = json.loads(path.read_text())
    data["environment"]["packages"]["pytest"] = "0.0.1"  # as if counted elsewhere
    for b in data["benchmarks"].values():
        b["instructions"] *= 3  # numbers of that other environment: not comparable
    path.write_text(json.dumps(data))

    refused = _bench(project, "gate", "--on-mismatch", "refuse")
    assert refused.returncode == EXIT_CANNOT_COMPARE
    assert "packages.pytest: '0.0.1' (baseline)" in refused.stdout

    measured = _bench(project, "gate")
    assert measured.returncode == EXIT_OK, measured.stdout
    assert "measuring the baseline's commit" in measured.stdout
    assert "0 failed, 0 changed by 1% or more" in measured.stdout

    # what is measured in the worktree is the recorded commit, not the current tree
    (project / "benchmarks" / "test_bench_work.py").write_text(BENCH.format(n=4400))
    planted = _bench(project, "gate", "--same-run")
    assert planted.returncode == EXIT_REGRESSION, planted.stdout
    assert "FAIL test_bench_work.py::test_bench_work" in planted.stdout


EXAMPLE = ROOT / "examples" / "dmpbench-linear-baseline"


@needs_valgrind
@pytest.mark.slow
def test_the_example_plugin_gates_its_own_step_against_its_baseline(tmp_path: Path) -> None:
    """The documented command of a plug-in project, on the example plug-in."""
    out = tmp_path / "counts.json"
    proc = _bench(EXAMPLE, "gate", "--out", str(out), warm=True)
    assert proc.returncode == EXIT_OK, proc.stdout + proc.stderr
    counts = json.loads(out.read_text())["benchmarks"]
    assert set(counts) == {
        "test_bench_linear.py::test_bench_linear_fit",
        "test_bench_linear.py::test_bench_linear_step",
    }
    assert all(b["instructions"] > 0 for b in counts.values())
