"""The instruction gate's settings: ``[tool.dmpbench.bench]`` of a project's pyproject.toml.

Every key is optional::

    [tool.dmpbench.bench]
    paths = ["tests/benchmarks"]          # what pytest collects
    pytest-args = ["-m", "not slow"]      # more pytest arguments
    baseline = "tests/benchmarks/instructions.json"
    calls = 10                            # counted calls of benchmark(fn)
    fail = 0.05                           # fail at +5 % instructions per call
    report = 0.01                         # list every change of 1 % or more
    packages = ["numpy"]                  # their versions are part of the environment
    run-env = {JIT_CPU = "haswell"}       # environment variables set in counted runs
    unset-env = ["JIT_DISABLE"]           # environment variables removed from them
    worktree-setup = []                   # command run in a worktree of the baseline commit
                                          # ("{python}": the interpreter counting)
    worktree-pythonpath = ["src"]         # prepended to PYTHONPATH for that worktree
    worktree-check = ["mypackage"]        # modules that must import from that worktree

    [tool.dmpbench.bench.fail-per-benchmark]
    "test_bench_x.py::test_bench_y" = 0.08

``run-env`` and ``unset-env`` are where a project names its JIT compiler's settings (the
CPU it compiles for, the switch that would disable it): both are part of the environment
that :func:`dmpbench.bench.environment.describe` records, so a baseline counted with other
values is never compared with this run.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .environment import RUN_SETTINGS

#: What an environment variable's name may be (POSIX: letters, digits, underscores).
_ENV_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class BenchConfig:
    """Settings of one project's instruction gate (see the module docstring)."""

    root: Path
    paths: tuple[str, ...] = ("tests/benchmarks",)
    pytest_args: tuple[str, ...] = ()
    baseline: str = "tests/benchmarks/instructions.json"
    calls: int = 10
    fail: float = 0.05
    report: float = 0.01
    packages: tuple[str, ...] = ()
    run_env: dict[str, str] = field(default_factory=dict)
    unset_env: tuple[str, ...] = ()
    worktree_setup: tuple[str, ...] = ()
    worktree_pythonpath: tuple[str, ...] = ()
    worktree_check: tuple[str, ...] = ()
    fail_per_benchmark: dict[str, float] = field(default_factory=dict)

    def fail_threshold(self, key: str) -> float:
        """The failing change of one benchmark (its own, else :attr:`fail`)."""
        return self.fail_per_benchmark.get(key, self.fail)

    @property
    def baseline_path(self) -> Path:
        return self.root / self.baseline


_KEYS = {
    "paths": "paths",
    "pytest-args": "pytest_args",
    "baseline": "baseline",
    "calls": "calls",
    "fail": "fail",
    "report": "report",
    "packages": "packages",
    "run-env": "run_env",
    "unset-env": "unset_env",
    "worktree-setup": "worktree_setup",
    "worktree-pythonpath": "worktree_pythonpath",
    "worktree-check": "worktree_check",
    "fail-per-benchmark": "fail_per_benchmark",
}


def load(root: str | Path = ".", *, strict: bool = True) -> BenchConfig:
    """The settings of the project at ``root`` (defaults without a pyproject.toml).

    Parameters
    ----------
    root : str or pathlib.Path
        The project's directory.
    strict : bool
        Refuse unknown keys (default); without it they are ignored (a recorded commit's
        file, which may spell settings as an older version did).

    Raises
    ------
    ValueError
        On an unknown key (when ``strict``) or a value of the wrong type.
    """
    root = Path(root).resolve()
    pyproject = root / "pyproject.toml"
    table: dict[str, Any] = {}
    if pyproject.is_file():
        data = tomllib.loads(pyproject.read_text())
        table = data.get("tool", {}).get("dmpbench", {}).get("bench", {})
    unknown = sorted(set(table) - set(_KEYS))
    if unknown and strict:
        raise ValueError(
            f"{pyproject}: unknown [tool.dmpbench.bench] keys {unknown} (known: {sorted(_KEYS)})"
        )
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        if key not in _KEYS:
            continue
        name = _KEYS[key]
        default = getattr(BenchConfig, name, None)
        if name == "fail_per_benchmark":
            if not isinstance(value, dict) or not all(
                isinstance(v, int | float) for v in value.values()
            ):
                raise ValueError(f"{pyproject}: {key} must map benchmark names to numbers")
            kwargs[name] = {str(k): float(v) for k, v in value.items()}
        elif name == "run_env":
            if not isinstance(value, dict) or not all(isinstance(v, str) for v in value.values()):
                raise ValueError(f"{pyproject}: {key} must map variable names to strings")
            kwargs[name] = dict(value)
        elif isinstance(default, tuple):
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise ValueError(f"{pyproject}: {key} must be a list of strings")
            kwargs[name] = tuple(value)
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{pyproject}: {key} must be a number")
            kwargs[name] = float(value)
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{pyproject}: {key} must be an integer")
            kwargs[name] = value
        else:
            if not isinstance(value, str):
                raise ValueError(f"{pyproject}: {key} must be a string")
            kwargs[name] = value
    cfg = BenchConfig(root=root, **kwargs)
    if cfg.calls < 1:
        raise ValueError(f"{pyproject}: calls must be >= 1")
    if not 0 < cfg.report <= cfg.fail:
        raise ValueError(f"{pyproject}: need 0 < report <= fail, got {cfg.report}, {cfg.fail}")
    _check_env(cfg, pyproject)
    return cfg


def _check_env(cfg: BenchConfig, pyproject: Path) -> None:
    """``run-env`` and ``unset-env`` name valid variables, and no variable is in both."""
    for name in (*cfg.run_env, *cfg.unset_env):
        if not _ENV_NAME.fullmatch(name):
            raise ValueError(f"{pyproject}: {name!r} is not an environment variable's name")
    both = sorted(set(cfg.run_env) & set(cfg.unset_env))
    if both:
        raise ValueError(f"{pyproject}: {both} both set (run-env) and removed (unset-env)")
    tool = sorted(set(cfg.unset_env) & set(RUN_SETTINGS))
    if tool:
        raise ValueError(f"{pyproject}: unset-env {tool}: every counted run sets them")
