"""The instruction gate's settings: ``[tool.dmpbench.bench]`` of a project's pyproject.toml.

Every key is optional::

    [tool.dmpbench.bench]
    paths = ["tests/benchmarks"]          # what pytest collects
    pytest-args = ["-m", "not slow"]      # more pytest arguments
    baseline = "tests/benchmarks/instructions.json"
    calls = 10                            # counted calls of benchmark(fn)
    fail = 0.05                           # fail at +5 % instructions per call
    report = 0.01                         # list every change of 1 % or more
    packages = ["numpy", "numba"]         # their versions are part of the environment
    numba-cpu = "haswell"                 # numba's target CPU in counted runs
    worktree-setup = []                   # command run in a worktree of the baseline commit
                                          # ("{python}": the interpreter counting)
    worktree-pythonpath = ["src"]         # prepended to PYTHONPATH for that worktree
    worktree-check = ["mypackage"]        # modules that must import from that worktree

    [tool.dmpbench.bench.fail-per-benchmark]
    "test_bench_x.py::test_bench_y" = 0.08
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Packages whose versions are recorded unless a project names its own.
DEFAULT_PACKAGES = ("numpy", "scipy", "numba", "llvmlite")
#: numba's target CPU in counted runs.  valgrind reports a CPU without AVX-512, so code
#: compiled for the host would not load from the cache under it (and would differ from
#: machine to machine): every counted run compiles for this one instead.
DEFAULT_NUMBA_CPU = "haswell"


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
    packages: tuple[str, ...] = DEFAULT_PACKAGES
    numba_cpu: str = DEFAULT_NUMBA_CPU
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
    "numba-cpu": "numba_cpu",
    "worktree-setup": "worktree_setup",
    "worktree-pythonpath": "worktree_pythonpath",
    "worktree-check": "worktree_check",
    "fail-per-benchmark": "fail_per_benchmark",
}


def load(root: str | Path = ".") -> BenchConfig:
    """The settings of the project at ``root`` (defaults without a pyproject.toml).

    Raises
    ------
    ValueError
        On an unknown key or a value of the wrong type.
    """
    root = Path(root).resolve()
    pyproject = root / "pyproject.toml"
    table: dict[str, Any] = {}
    if pyproject.is_file():
        data = tomllib.loads(pyproject.read_text())
        table = data.get("tool", {}).get("dmpbench", {}).get("bench", {})
    unknown = sorted(set(table) - set(_KEYS))
    if unknown:
        raise ValueError(
            f"{pyproject}: unknown [tool.dmpbench.bench] keys {unknown} (known: {sorted(_KEYS)})"
        )
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        name = _KEYS[key]
        default = getattr(BenchConfig, name, None)
        if name == "fail_per_benchmark":
            if not isinstance(value, dict) or not all(
                isinstance(v, int | float) for v in value.values()
            ):
                raise ValueError(f"{pyproject}: {key} must map benchmark names to numbers")
            kwargs[name] = {str(k): float(v) for k, v in value.items()}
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
    return cfg
