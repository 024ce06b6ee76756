"""The ``dmpbench run`` and ``dmpbench report`` subcommands: a results directory and its report.

Each command is a pair ``*_arguments(parser)`` / ``run_*(args) -> exit code``
that :data:`dmpbench.reports.cli.BUILTIN_COMMANDS` wires into the parser.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .check import add_plugin_argument, load_plugins
from .common import (
    CLIError,
    load_registries,
    positive_int,
    positive_seconds,
    select_scenarios,
    select_variants,
    sweep,
)


def run_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``dmpbench run``."""
    p.add_argument("--suite", action="append", metavar="NAME", help="run a suite (repeatable)")
    p.add_argument("--scenario", nargs="+", metavar="NAME", help="scenarios to run")
    p.add_argument("--variant", nargs="+", metavar="NAME", help="variants (default: all)")
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="results directory")
    p.add_argument(
        "--jobs",
        type=positive_int,
        default=1,
        metavar="N",
        help="parallel worker processes (-1: all cores)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep finished cells in DIR and compute only the others",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the earlier run in DIR (without it, an existing run is refused)",
    )
    p.add_argument(
        "--cell-timeout",
        type=positive_seconds,
        default=None,
        metavar="SECONDS",
        help="time limit of every cell (default: 60 s + 10 ms per step of the scenario)",
    )
    p.add_argument(
        "--allow-failed",
        action="store_true",
        help="exit 0 even if cells failed or timed out",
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


def run_run(args: argparse.Namespace) -> int:
    """``dmpbench run``: the chosen scenarios x variants into ``--out``."""
    load_registries()
    load_plugins(args)
    names = select_scenarios(args)
    var = select_variants(args)
    if args.executor == "dask" and not args.scheduler:
        raise CLIError("--executor dask needs --scheduler ADDRESS")
    code = sweep(
        names,
        var,
        args.out,
        args.jobs,
        args.resume,
        progress=not args.quiet,
        executor=args.executor,
        scheduler=args.scheduler,
        overwrite=args.overwrite,
        cell_timeout=args.cell_timeout,
        allow_failed=args.allow_failed,
        command=getattr(args, "_argv", None),
    )
    print(f"results: {args.out / 'results.csv'}")
    return code


def report_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``dmpbench report``."""
    p.add_argument("results", type=Path, metavar="DIR", help="a results directory of 'run'")
    p.add_argument("--out", required=True, type=Path, metavar="OUT", help="report directory")
    p.add_argument(
        "--allow-missing",
        action="store_true",
        help="report an incomplete run, listing what is missing, instead of failing",
    )


def run_report(args: argparse.Namespace) -> int:
    """``dmpbench report``: tables, figures and ``index.md`` of a results directory."""
    from ..report import build_report

    index = build_report(args.results, args.out, allow_missing=args.allow_missing)
    print(f"report: {index}")
    return 0
