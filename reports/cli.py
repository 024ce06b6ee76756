"""The ``dmpbench`` command line.

This module is the one place that wires the command line: it lists every
subcommand (:data:`BUILTIN_COMMANDS`) and builds the parser (:func:`build_parser`).
A :class:`Command` is a name, a one-line help, a function adding its arguments
to an ``argparse`` sub-parser and a function running it; the modules
implementing commands (:mod:`dmpbench.reports.check`,
:mod:`dmpbench.reports.compare`) export those two functions and do not import
this module.  Commands live in :data:`COMMANDS`, a
:class:`dmpbench.registry.Registry`; code that embeds dmpbench (a plug-in, a
development tool) adds one before calling :func:`main`::

    from dmpbench.reports.cli import Command, main, register_command
    register_command(Command("hello", "say hello", add_arguments, run))

Errors a user can cause (unknown names, missing directories, bad values) are
reported on stderr as ``dmpbench: error: ...`` with exit code 2, without a
traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..registry import Registry
from ..source import committed_results_dir
from . import check
from .check import add_plugin_argument, load_plugins

# The variants work on tiny matrices (N ~ 30): BLAS threads only add overhead and
# oversubscribe the cores that the sweep's worker processes use.  Set before numpy
# is imported; a value the user exported wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

#: Exit code of usage and input errors.
EXIT_USAGE = 2


class CLIError(Exception):
    """A user error: printed without traceback, exit code 2."""


@dataclass(frozen=True)
class Command:
    """One ``dmpbench`` subcommand.

    Attributes
    ----------
    name : str
        The subcommand (``dmpbench <name>``).
    help : str
        One line for ``dmpbench --help``.
    add_arguments : callable
        ``add_arguments(parser)`` adds the subcommand's arguments.
    run : callable
        ``run(args) -> int`` executes it and returns the exit code.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def _validate(command: Command) -> None:
    if not command.name or " " in command.name:
        raise ValueError(f"invalid command name {command.name!r}")


#: The subcommands by name, in registration order (the order of ``dmpbench --help``).
COMMANDS: Registry[Command] = Registry(
    "command", validate=_validate, describe=lambda c: f"the command running {c.run.__qualname__}"
)


def register_command(command: Command) -> Command:
    """Add a subcommand (the same command again is fine; another under a taken name
    raises ``ValueError``)."""
    return COMMANDS.register(command)


def commands() -> list[Command]:
    """The registered subcommands, in registration order."""
    return COMMANDS.values()


# --------------------------------------------------------------------------- #
# helpers
# --------------------------------------------------------------------------- #
def _load_registries() -> None:
    """Import the packages whose import registers variants, scenarios and metrics."""
    from .. import (
        metrics,  # noqa: F401
        scenarios,  # noqa: F401
        variants,  # noqa: F401
    )


def _select_scenarios(args: argparse.Namespace) -> list[str]:
    from ..scenarios import scenario as sc

    names: list[str] = []
    for suite in args.suite or []:
        names += sc.suite(suite)
    for name in args.scenario or []:
        sc.get(name)
        names.append(name)
    if not names:
        raise CLIError("choose scenarios with --suite NAME or --scenario NAME ...")
    return list(dict.fromkeys(names))


def _select_variants(args: argparse.Namespace) -> list[str]:
    from .. import variants

    names = args.variant or variants.available()
    for name in names:
        variants.get(name)
    return list(dict.fromkeys(names))


def _sweep(
    scenario_names: list[str],
    variant_names: list[str],
    out: Path,
    jobs: int,
    resume: bool,
    progress: bool = True,
    executor: str = "local",
    scheduler: str | None = None,
    metric_names: list[str] | None = None,
) -> None:
    from functools import partial

    from ..metrics.registry import available, evaluate
    from ..scenarios.executors import make_executor
    from ..scenarios.sweep import run_sweep

    # the explicit metric list is stored with every cell: resume refuses another one
    metric_names = list(metric_names) if metric_names is not None else available()

    try:
        pool = make_executor(executor, jobs, scheduler)
    except (ValueError, OSError, TimeoutError) as exc:
        raise CLIError(f"cannot start the {executor} executor: {exc}") from exc
    try:
        records = run_sweep(
            scenario_names,
            variant_names,
            out,
            jobs=jobs,
            resume=resume,
            evaluate=partial(evaluate, names=metric_names),
            progress=progress,
            executor=pool,
            metric_names=metric_names,
        )
    finally:
        pool.close()
    failed = [r for r in records if r["status"] == "failed"]
    for r in failed:
        print(
            f"dmpbench: cell {r['scenario']} x {r['variant']} failed: {r['note']}", file=sys.stderr
        )


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(f"expected a positive integer or -1, got {value}")
    return value


# --------------------------------------------------------------------------- #
# built-in commands
# --------------------------------------------------------------------------- #
def _run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--suite", action="append", metavar="NAME", help="run a suite (repeatable)")
    p.add_argument("--scenario", nargs="+", metavar="NAME", help="scenarios to run")
    p.add_argument("--variant", nargs="+", metavar="NAME", help="variants (default: all)")
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="results directory")
    p.add_argument(
        "--jobs",
        type=_positive_int,
        default=1,
        metavar="N",
        help="parallel worker processes (-1: all cores)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep finished cells in DIR and compute only the others",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="where cells run: local processes (joblib, --jobs) or a Dask cluster (--scheduler)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="dask.distributed scheduler address, e.g. tcp://10.0.0.5:8786 (with --executor dask)",
    )
    add_plugin_argument(p)


def _run(args: argparse.Namespace) -> int:
    _load_registries()
    load_plugins(args)
    names = _select_scenarios(args)
    var = _select_variants(args)
    if args.executor == "dask" and not args.scheduler:
        raise CLIError("--executor dask needs --scheduler ADDRESS")
    _sweep(
        names,
        var,
        args.out,
        args.jobs,
        args.resume,
        progress=not args.quiet,
        executor=args.executor,
        scheduler=args.scheduler,
    )
    print(f"results: {args.out / 'results.csv'}")
    return 0


def _list_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "what",
        nargs="?",
        default="all",
        choices=("all", "variants", "scenarios", "suites", "metrics"),
    )
    p.add_argument(
        "--all",
        action="store_true",
        help=f"list every scenario of large suites (over {LIST_SUITE_LIMIT} members) too",
    )
    add_plugin_argument(p)


#: Suites with more members than this are summarised in one line by ``list``.
LIST_SUITE_LIMIT = 50


def _list(args: argparse.Namespace) -> int:
    _load_registries()
    broken = load_plugins(args)
    from .. import variants
    from ..metrics import registry as mreg
    from ..scenarios import scenario as sc

    out: list[str] = []
    if args.what in ("all", "variants"):
        out.append("variants:")
        for name in variants.available():
            cls = variants.get(name)
            caps = ", ".join(sorted(cls.capabilities)) or "-"
            out.append(f"  {name:<16} {cls.label:<30} capabilities: {caps}")
    members: dict[str, list[str]] = {}
    unavailable: dict[str, str] = {}
    for name in sc.suites():
        try:
            members[name] = sc.suite(name)
        except ValueError as exc:  # e.g. an optional data package is not installed
            unavailable[name] = str(exc)
    large = {n: m for n, m in members.items() if len(m) > LIST_SUITE_LIMIT and not args.all}
    hidden = {x for m in large.values() for x in m}
    if args.what in ("all", "scenarios"):
        out.append("scenarios:")
        for name in sc.available():
            if name in hidden:
                continue
            s = sc.get(name)
            needs = ", ".join(sorted(s.capabilities)) or "-"
            fig = f"[{s.figure}] " if s.figure else ""
            out.append(f"  {name:<22} {fig}{s.description} (needs: {needs})")
        for name, m in large.items():
            out.append(f"  ({len(m)} scenarios of suite '{name}': dmpbench list scenarios --all)")
    if args.what in ("all", "suites"):
        out.append("suites:")
        for name, m in members.items():
            shown = ", ".join(m) if name not in large else f"{len(m)} scenarios ({m[0]}, ...)"
            out.append(f"  {name:<16} {shown}")
        for name, why in unavailable.items():
            out.append(f"  {name:<16} (unavailable: {why})")
    if args.what in ("all", "metrics"):
        out.append("metrics:")
        for name in mreg.available():
            m = mreg.get(name)
            units = f" [{m.units}]" if m.units else ""
            first = m.description.splitlines()[0] if m.description else ""
            out.append(f"  {name:<28} {first}{units}")
    if broken:
        out += ["broken plug-ins:", *(f"  {line}" for line in broken)]
    print("\n".join(out))
    return 0


def _report_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("results", type=Path, metavar="DIR", help="a results directory of 'run'")
    p.add_argument("--out", required=True, type=Path, metavar="OUT", help="report directory")


def _report(args: argparse.Namespace) -> int:
    from .report import build_report

    index = build_report(args.results, args.out)
    print(f"report: {index}")
    return 0


def paper_variants() -> list[str]:
    """The variants ``reproduce`` runs: every registered position-space variant.

    The paper's figures are position trajectories; variants declaring the
    ``orientation`` capability work on poses and are left out.
    """
    from .. import variants

    return [v for v in variants.available() if "orientation" not in variants.get(v).capabilities]


def suite_variants(scenario_names: Sequence[str]) -> list[str]:
    """The :func:`paper_variants` that can run at least one of ``scenario_names``.

    A variant whose ``requires`` (scenario features it cannot run without, e.g.
    the MPC variants' ``kinematic_limits``) no scenario offers is left out
    rather than filling the report with not-applicable cells.
    """
    from .. import variants
    from ..scenarios import scenario as sc

    offered = [sc.get(name).capabilities for name in scenario_names]
    return [
        v for v in paper_variants() if any(variants.get(v).requires <= caps for caps in offered)
    ]


def pose_variants(_scenario_names: Sequence[str]) -> list[str]:
    """The variants that work on poses (declare ``orientation``)."""
    from .. import variants

    return [v for v in variants.available() if "orientation" in variants.get(v).capabilities]


@dataclass(frozen=True)
class Reproduction:
    """A suite ``dmpbench reproduce --suite NAME`` runs, and how it is reported.

    Attributes
    ----------
    suite : str
        The scenario suite.
    results : str
        Folder under the repository's ``results/`` written by default
        (:func:`dmpbench.source.committed_results_dir`).
    variants : callable
        ``variants(scenario_names) -> [variant, ...]``.
    metrics : callable
        ``metrics() -> [metric, ...]`` evaluated per cell, or None for every metric.
    report : str
        ``"module:function"`` building the report: ``function(run_dir, out_dir) -> index``.
    """

    suite: str
    results: str
    variants: Callable[[Sequence[str]], list[str]]
    metrics: Callable[[], list[str] | None]
    report: str

    def build_report(self, run_dir: Path, out_dir: Path) -> Path:
        """Write the report of ``run_dir`` into ``out_dir``; return its index."""
        module, _, fn = self.report.partition(":")
        return Path(getattr(importlib.import_module(module), fn)(run_dir, out_dir))


def _lasa_metrics() -> list[str]:
    from ..scenarios.lasa import grid_config

    return [str(m) for m in grid_config()["metrics"]]


#: The suites ``reproduce`` knows.  ``paper``: every position variant, every
#: metric; ``lasa``: the variants that apply, the metrics of ``lasa.toml``.
REPRODUCTIONS: dict[str, Reproduction] = {
    "paper": Reproduction(
        "paper",
        "paper",
        lambda _names: paper_variants(),
        lambda: None,
        "dmpbench.reports.report:build_report",
    ),
    "pose": Reproduction(
        "pose",
        "pose",
        pose_variants,
        lambda: None,
        "dmpbench.reports.report:build_report",
    ),
    "lasa": Reproduction(
        "lasa",
        "lasa",
        suite_variants,
        _lasa_metrics,
        "dmpbench.reports.lasa_report:build_lasa_report",
    ),
}


def _reproduce_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--suite",
        default="paper",
        metavar="NAME",
        help=f"suite to reproduce: {', '.join(REPRODUCTIONS)} (default: paper)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="report directory (default: results/<suite> of the source checkout)",
    )
    p.add_argument(
        "--keep-run",
        type=Path,
        metavar="RUNDIR",
        help="keep the raw run (trajectories, step times) in RUNDIR",
    )
    p.add_argument(
        "--jobs",
        type=_positive_int,
        default=min(2, os.cpu_count() or 1),
        metavar="N",
        help="parallel worker processes (default: 2)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _reproduce(args: argparse.Namespace) -> int:
    """Run a :data:`REPRODUCTIONS` suite (default ``paper``) and write its report."""
    repro = REPRODUCTIONS.get(args.suite)
    if repro is None:
        raise CLIError(
            f"unknown suite '{args.suite}' for reproduce; choose from {', '.join(REPRODUCTIONS)}"
        )
    _load_registries()
    from ..scenarios import scenario as sc

    out = args.out if args.out is not None else committed_results_dir(repro.results)
    if out is None:
        raise CLIError(
            "dmpbench is not running from its source checkout, so there is no results/ "
            "folder to write to; pass --out DIR"
        )
    t0 = time.perf_counter()
    tmp = None
    if args.keep_run is None:
        tmp = tempfile.mkdtemp(prefix="dmpbench-run-")
        run_dir = Path(tmp)
    else:
        run_dir = args.keep_run
    try:
        names = sc.suite(repro.suite)
        _sweep(
            names,
            repro.variants(names),
            run_dir,
            args.jobs,
            False,
            progress=not args.quiet,
            metric_names=repro.metrics(),
        )
        index = repro.build_report(run_dir, out)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"report: {index} ({time.perf_counter() - t0:.1f} s)")
    return 0


def _compare_args(p: argparse.ArgumentParser) -> None:
    from . import compare  # pandas: only when the parser is built

    compare.add_arguments(p)


def _compare(args: argparse.Namespace) -> int:
    from . import compare

    return compare.run(args)


#: Every subcommand of ``dmpbench``, in the order of ``dmpbench --help``.
BUILTIN_COMMANDS: tuple[Command, ...] = (
    Command("run", "run scenarios x variants into a results directory", _run_args, _run),
    Command("list", "list variants, scenarios, suites and metrics", _list_args, _list),
    Command(
        "report", "tables, figures and index.md from a results directory", _report_args, _report
    ),
    Command(
        "reproduce",
        "run the paper suite (or --suite lasa) with the position variants, write its report",
        _reproduce_args,
        _reproduce,
    ),
    Command(
        "check",
        "check variants against the Variant contract (conformance)",
        check.add_arguments,
        check.run,
    ),
    Command("compare", "compare two run directories metric by metric", _compare_args, _compare),
)
for _cmd in BUILTIN_COMMANDS:
    register_command(_cmd)


# --------------------------------------------------------------------------- #
# entry point
# --------------------------------------------------------------------------- #
def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="dmpbench",
        description="Benchmark DMP variants on generalization scenarios (DMP++ paper grid).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for cmd in commands():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        cmd.add_arguments(p)
        p.set_defaults(_run=cmd.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``dmpbench`` with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except (CLIError, ValueError, KeyError, FileNotFoundError, NotADirectoryError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"dmpbench: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(
            "dmpbench: interrupted (finished cells are kept; rerun with --resume)", file=sys.stderr
        )
        return 130


if __name__ == "__main__":  # pragma: no cover
    # ``python -m dmpbench.reports.cli``: run the imported module's main, where extra
    # subcommand modules register themselves (not this ``__main__`` copy).
    from .cli import main as _main

    sys.exit(_main())
