"""Count the instructions of a project's benchmarks: pytest under callgrind, then the counts.

:func:`count` runs the project's benchmarks twice with the counting plug-in
(:mod:`dmpbench.bench.pytest_plugin`):

1. natively, which leaves in its on-disk cache whatever the project's JIT compiler
   compiles (for the CPU the project's ``run-env`` names) and checks that the benchmarks
   pass;
2. under ``valgrind --tool=callgrind --instr-atstart=no``, where only the counted calls
   run instrumented: imports, set-up and the warm-up calls run at valgrind's
   uninstrumented speed and count nothing.

Each benchmark's count is its dump's total minus the dump of an empty callable counted
the same number of times (the harness's own loop and client requests), divided by the
number of calls: instructions per call.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import environment
from .callgrind import read_dumps
from .config import BenchConfig

#: Format tag of a counts file (a counted run or a baseline).
FORMAT = "dmpbench-instructions/1"
#: Functions kept per benchmark for the blame table: this share of the total or more ...
FUNCTION_SHARE = 0.002
#: ... and at most this many.
FUNCTION_LIMIT = 40
#: callgrind's options of a counted run.
VALGRIND_ARGS = (
    "--tool=callgrind",
    "--instr-atstart=no",  # instrumented only between the plug-in's client requests
    "--compress-strings=no",
    "--compress-pos=no",
    "-q",
)


class BenchError(RuntimeError):
    """A counted run could not be made (no valgrind, failing benchmarks, unreadable dumps)."""


@dataclass(frozen=True)
class Target:
    """Where and how to run the benchmarks: a project directory and its ``PYTHONPATH``."""

    cwd: Path
    pythonpath: tuple[Path, ...] = ()
    python: str = sys.executable
    #: Keep the current directory off ``sys.path`` (``PYTHONSAFEPATH``): a worktree's own
    #: folders must not shadow its ``pythonpath``.
    safe: bool = False


def run_env(cfg: BenchConfig, target: Target) -> dict[str, str]:
    """The environment of both runs: this process's, with the tool's
    :data:`~dmpbench.bench.environment.RUN_SETTINGS` and the project's ``run-env`` set,
    the project's ``unset-env`` removed, and the target's path."""
    env = dict(os.environ)
    env.update(environment.settings(cfg.run_env))
    for name in cfg.unset_env:
        env.pop(name, None)
    if target.safe:
        env["PYTHONSAFEPATH"] = "1"
    if target.pythonpath:
        parts = [str(p) for p in target.pythonpath]
        if env.get("PYTHONPATH"):
            parts.append(env["PYTHONPATH"])
        env["PYTHONPATH"] = os.pathsep.join(parts)
    return env


def _pytest(
    cfg: BenchConfig, target: Target, records: Path, native: bool, extra: Sequence[str]
) -> list[str]:
    cmd = [target.python, "-m", "pytest", "-p", "no:benchmark", "-p", "no:cacheprovider"]
    cmd += ["-p", "dmpbench.bench.pytest_plugin", "--instructions-out", str(records)]
    cmd += ["--instructions-calls", str(cfg.calls), "-q", "-rs", "--durations=5"]
    if native:
        cmd.append("--instructions-native")
    return [*cmd, *cfg.paths, *cfg.pytest_args, *extra]


def _run(cmd: list[str], env: dict[str, str], cwd: Path, what: str) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, check=False)
    if proc.returncode != 0:
        raise BenchError(f"{what} failed (exit {proc.returncode}): {' '.join(cmd)}")
    return time.perf_counter() - t0


def count(
    cfg: BenchConfig,
    target: Target | None = None,
    *,
    extra_pytest: Sequence[str] = (),
    keep: Path | None = None,
    warm: bool = True,
) -> dict[str, Any]:
    """Count the benchmarks of ``cfg`` (run in ``target``); the counts file's content.

    Parameters
    ----------
    cfg : BenchConfig
        The project's settings.
    target : Target, optional
        Where to run (default: the project's own directory).
    extra_pytest : sequence of str
        More pytest arguments (e.g. ``-k dmp``).
    keep : pathlib.Path, optional
        A directory to keep callgrind's dump files in (default: a temporary one, removed).
    warm : bool
        Run the native pass first (default).  Without it, whatever the JIT compiler has
        not cached yet compiles under valgrind: slow, though never counted.

    Raises
    ------
    BenchError
        If valgrind is missing, a run fails or a benchmark's dump is missing.
    """
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        raise BenchError(
            "valgrind is not installed: the instruction counts need callgrind "
            "(Debian: apt-get install valgrind)"
        )
    target = target or Target(cfg.root)
    env = run_env(cfg, target)
    work = Path(tempfile.mkdtemp(prefix="dmpbench-bench-")) if keep is None else keep
    work.mkdir(parents=True, exist_ok=True)
    try:
        native = 0.0
        if warm:
            native = _run(
                _pytest(cfg, target, work / "native.json", True, extra_pytest),
                env,
                target.cwd,
                "the native run of the benchmarks",
            )
        cmd = [valgrind, *VALGRIND_ARGS, f"--callgrind-out-file={work}/callgrind.out.%p"]
        counted = _run(
            cmd + _pytest(cfg, target, work / "records.json", False, extra_pytest),
            env,
            target.cwd,
            "the run under callgrind",
        )
        records = json.loads((work / "records.json").read_text())["benchmarks"]
        dumps = read_dumps(work)
        benchmarks = {key: _per_call(key, rec, dumps) for key, rec in sorted(records.items())}
    finally:
        if keep is None:
            shutil.rmtree(work, ignore_errors=True)
    return {
        "format": FORMAT,
        "environment": _environment(cfg, target, env),
        "calls": cfg.calls,
        "seconds": {"native": round(native, 1), "callgrind": round(counted, 1)},
        "benchmarks": benchmarks,
    }


def _per_call(key: str, rec: dict[str, Any], dumps: dict[str, Any]) -> dict[str, Any]:
    try:
        dump, harness = dumps[rec["label"]], dumps[rec["harness"]]
    except KeyError as exc:
        raise BenchError(f"{key}: no callgrind dump labelled {exc.args[0]!r}") from None
    calls = int(rec["calls"])
    net = dump.total - harness.total
    keep = sorted(dump.functions.items(), key=lambda kv: -kv[1])
    floor = FUNCTION_SHARE * dump.total
    functions = {n: round(c / calls, 1) for n, c in keep[:FUNCTION_LIMIT] if c >= floor}
    return {
        "instructions": round(net / calls, 1),
        "calls": calls,
        "total": dump.total,
        "harness": harness.total,
        "functions": functions,
        "extra_info": rec.get("extra_info", {}),
    }


#: Prints :func:`~dmpbench.bench.environment.describe` of the interpreter it runs in, for
#: the arguments in ``argv[2]`` (JSON), from the environment module at ``argv[1]``: this
#: tool's, not the one of a measured worktree (which may be of another version).
_DESCRIBE = """\
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("_counted_environment", sys.argv[1])
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
print(json.dumps(module.describe(*json.loads(sys.argv[2]))))
"""


def describe(cfg: BenchConfig) -> dict[str, Any]:
    """The environment of a counted run of ``cfg`` made with this interpreter."""
    return environment.describe(cfg.packages, cfg.run_env, cfg.unset_env)


def _environment(cfg: BenchConfig, target: Target, env: dict[str, str]) -> dict[str, Any]:
    """The environment as the benchmarks' interpreter sees it."""
    if Path(target.python).resolve() == Path(sys.executable).resolve() and not target.pythonpath:
        return describe(cfg)
    args = json.dumps([list(cfg.packages), cfg.run_env, list(cfg.unset_env)])
    out = subprocess.run(
        [target.python, "-c", _DESCRIBE, environment.__file__, args],
        cwd=target.cwd,
        env=env,
        capture_output=True,
        text=True,
    )
    if out.returncode != 0:
        raise BenchError(f"could not describe the environment of {target.python}: {out.stderr}")
    return dict(json.loads(out.stdout))
