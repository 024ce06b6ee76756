"""``dmpbench bench``: count, gate and baseline, for this repository or any plug-in project.

::

    dmpbench bench count    [--out FILE]   # count the benchmarks, print and save the counts
    dmpbench bench gate     [--counts FILE] [--fail 0.05] [--report 0.01]
    dmpbench bench baseline [--out FILE]   # count and write the committed baseline

Settings come from ``[tool.dmpbench.bench]`` in the project's pyproject.toml
(:mod:`dmpbench.bench.config`), found in ``--project`` (default: the current directory).
Exit codes: 0 passed, 1 a regression (or a missing benchmark), 2 a usage or run error,
3 the baseline cannot be compared (another environment and no commit to measure).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

from . import environment
from .config import BenchConfig
from .config import load as load_config
from .gate import compare, verdict
from .runner import FORMAT, BenchError, count, describe
from .worktree import head_commit, measure_commit

EXIT_OK, EXIT_REGRESSION, EXIT_USAGE, EXIT_CANNOT_COMPARE = 0, 1, 2, 3


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``dmpbench bench``."""
    p.add_argument(
        "--project", type=Path, default=Path("."), help="the project (its pyproject.toml)"
    )
    sub = p.add_subparsers(dest="bench_command", metavar="ACTION", required=True)
    c = sub.add_parser("count", help="count instructions per call of every benchmark")
    c.add_argument("--out", type=Path, help="write the counts here (JSON)")
    g = sub.add_parser("gate", help="count and compare with the baseline; fail on a regression")
    g.add_argument("--baseline", type=Path, help="the baseline (default: the configured one)")
    g.add_argument("--counts", type=Path, help="compare these counts instead of counting now")
    g.add_argument("--out", type=Path, help="also write this run's counts here (JSON)")
    g.add_argument("--fail", type=float, help="failing change (default from the settings: 0.05)")
    g.add_argument("--report", type=float, help="listed change (default 0.01)")
    g.add_argument(
        "--on-mismatch",
        choices=("measure", "refuse"),
        default="measure",
        help="another environment than the baseline's: measure the baseline's commit in "
        "a worktree now (default), or stop with exit code 3",
    )
    g.add_argument(
        "--same-run",
        action="store_true",
        help="always measure the baseline's commit in this run, even in the same environment",
    )
    g.add_argument(
        "--allow-missing", action="store_true", help="a benchmark missing from the run passes"
    )
    b = sub.add_parser("baseline", help="count and write the baseline, with commit and environment")
    b.add_argument("--out", type=Path, help="where (default: the configured baseline)")
    b.add_argument(
        "--allow-dirty",
        action="store_true",
        help="record even with uncommitted changes (the commit then does not hold the code)",
    )
    for q in (c, g, b):
        q.add_argument(
            "--no-warm",
            action="store_true",
            help="skip the native pass that fills the JIT compiler's cache first (when it is warm)",
        )
        q.add_argument("pytest_args", nargs="*", help="more pytest arguments (after --)")


def _settings(args: argparse.Namespace) -> BenchConfig:
    cfg = load_config(args.project)
    changes: dict[str, Any] = {}
    if getattr(args, "fail", None) is not None:
        changes["fail"] = args.fail
    if getattr(args, "report", None) is not None:
        changes["report"] = args.report
    cfg = dataclasses.replace(cfg, **changes)
    if not 0 < cfg.report <= cfg.fail:
        raise ValueError(f"need 0 < --report <= --fail, got {cfg.report} and {cfg.fail}")
    return cfg


def read_counts(path: Path) -> dict[str, Any]:
    """A counts or baseline file, checked for its format.

    Raises
    ------
    ValueError
        If it is not one.
    """
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path}: not a dmpbench instruction-count file (format {FORMAT})")
    return data


def _write(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


def _counted(cfg: BenchConfig, extra: list[str], warm: bool = True) -> dict[str, Any]:
    commit, dirty = head_commit(cfg.root)  # before counting: the code that is counted
    counts = count(cfg, extra_pytest=extra, warm=warm)
    counts["commit"], counts["dirty"] = commit, dirty
    return counts


def _print_counts(counts: dict[str, Any]) -> None:
    print("| benchmark | instructions per call | counted calls |")
    print("| :--- | ---: | ---: |")
    for key, b in counts["benchmarks"].items():
        print(f"| {key} | {b['instructions']:,.0f} | {b['calls']} |")
    s = counts["seconds"]
    print(f"counted in {s['callgrind']:.0f} s under callgrind ({s['native']:.0f} s native run)")


def run(args: argparse.Namespace) -> int:
    """Run ``dmpbench bench ACTION``; the exit code."""
    try:
        cfg = _settings(args)
        extra = list(args.pytest_args)
        if args.bench_command == "count":
            counts = _counted(cfg, extra, not args.no_warm)
            _print_counts(counts)
            if args.out:
                _write(args.out, counts)
            return EXIT_OK
        if args.bench_command == "baseline":
            return _baseline(cfg, args, extra)
        return _gate(cfg, args, extra)
    except BenchError as exc:
        print(f"dmpbench bench: error: {exc}")
        return EXIT_USAGE


def _baseline(cfg: BenchConfig, args: argparse.Namespace, extra: list[str]) -> int:
    commit, dirty = head_commit(cfg.root)
    if dirty and not args.allow_dirty:
        raise BenchError(
            "uncommitted changes: commit first, so that the baseline's commit holds the "
            "code it counted (or --allow-dirty)"
        )
    counts = _counted(cfg, extra, not args.no_warm)
    out = args.out or cfg.baseline_path
    _write(out, counts)
    _print_counts(counts)
    print(f"baseline written to {out} (commit {commit}, {len(counts['benchmarks'])} benchmarks)")
    return EXIT_OK


def _gate(cfg: BenchConfig, args: argparse.Namespace, extra: list[str]) -> int:
    base_path = args.baseline or cfg.baseline_path
    if not base_path.is_file():
        raise BenchError(f"no baseline at {base_path}: make one with `dmpbench bench baseline`")
    baseline = read_counts(base_path)
    if args.counts:
        now = read_counts(args.counts)
        env_now = now["environment"]
    else:  # known before counting: a refusal costs nothing
        env_now = describe(cfg)
    diffs = environment.differences(baseline["environment"], env_now)
    commit = baseline.get("commit")
    why = ""
    if diffs or args.same_run:
        why = (
            "requested (--same-run)"
            if not diffs
            else "the environment differs:\n  " + ("\n  ".join(diffs))
        )
        elsewhere = args.counts and environment.differences(env_now, describe(cfg))
        if args.on_mismatch == "refuse" or not commit or elsewhere:
            print(f"dmpbench bench: cannot compare with {base_path}: {why}")
            if not commit:
                print("  and the baseline records no commit to measure in this run")
            if elsewhere:
                print(f"  and {args.counts} was counted in another environment than this one")
            return EXIT_CANNOT_COMPARE
    if not args.counts:
        now = _counted(cfg, extra, not args.no_warm)
    if args.out:
        _write(args.out, now)
    if why:
        print(f"measuring the baseline's commit {str(commit)[:12]} in this run: {why}")
        baseline = measure_commit(cfg, str(commit), extra_pytest=extra)
    rows = compare(baseline, now, cfg, allow_missing=args.allow_missing)
    print(verdict(rows, baseline, now, cfg))
    return EXIT_REGRESSION if any(r.failed for r in rows) else EXIT_OK
