"""The ``dmpbench run`` and ``dmpbench report`` subcommands: a results directory and its report.

Each command is a pair ``*_arguments(parser)`` / ``run_*(args) -> exit code``
that :data:`dmpbench.reports.cli.BUILTIN_COMMANDS` wires into the parser.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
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
from .suite_metrics import add_metric_argument, select_metrics


def run_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``dmpbench run``."""
    p.add_argument("--suite", action="append", metavar="NAME", help="run a suite (repeatable)")
    p.add_argument(
        "--scenario",
        nargs="+",
        metavar="NAME",
        help="scenarios to run: names or globs, e.g. 'lasa_Angle_*' (quote them)",
    )
    p.add_argument(
        "--shapes",
        action="append",
        metavar="A,B",
        help="only the LASA scenarios of these shapes (alone: of the lasa suite), e.g. Angle,Sine",
    )
    p.add_argument("--variant", nargs="+", metavar="NAME", help="variants (default: all)")
    add_metric_argument(p)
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
    p.add_argument(
        "--report",
        type=Path,
        metavar="OUT",
        help="then write the run's report into OUT, as 'dmpbench report DIR --out OUT' does",
    )
    add_figure_variants_argument(p)
    add_plugin_argument(p)


def run_run(args: argparse.Namespace) -> int:
    """``dmpbench run``: the chosen scenarios x variants into ``--out`` (and ``--report``).

    Each cell gets the metrics of :func:`~dmpbench.reports.cli.suite_metrics.select_metrics`:
    ``--metric``, else those the ``--suite`` declares (as ``reproduce`` evaluates them),
    else every registered metric.
    """
    if args.figure_variants and args.report is None:
        raise CLIError("--figure-variants chooses what a report's figures draw: add --report OUT")
    load_registries()
    load_plugins(args)
    names = select_scenarios(args)
    var = select_variants(args)
    metrics = select_metrics(args)
    if args.executor == "dask" and not args.scheduler:
        raise CLIError("--executor dask needs --scheduler ADDRESS")
    code = sweep(
        names,
        var,
        args.out,
        args.jobs,
        args.resume,
        progress=not args.quiet,
        metric_names=metrics,
        executor=args.executor,
        scheduler=args.scheduler,
        overwrite=args.overwrite,
        cell_timeout=args.cell_timeout,
        allow_failed=args.allow_failed,
        command=getattr(args, "command_line", None),
    )
    print(f"results: {args.out / 'results.csv'}")
    if args.report is not None:
        write_report(args.out, args.report, figure_variants=args.figure_variants)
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
    add_figure_variants_argument(p)


def add_figure_variants_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--figure-variants`` (the variants the report's figures draw)."""
    p.add_argument(
        "--figure-variants",
        nargs="+",
        metavar="NAME",
        help="variants the figures draw instead of the built-in ones (a b, or a,b); "
        "+NAME draws NAME as well",
    )


def run_report(args: argparse.Namespace) -> int:
    """``dmpbench report``: tables, figures and ``index.md`` of a results directory.

    A run of LASA cells only gets the ranked LASA report
    (:func:`dmpbench.reports.lasa_report.build_lasa_report`); a run of LASA and other
    cells the report of every cell in ``OUT`` and the LASA report in ``OUT/lasa``.
    """
    write_report(args.results, args.out, args.allow_missing, args.figure_variants)
    return 0


def write_report(
    results: Path,
    out: Path,
    allow_missing: bool = False,
    figure_variants: Sequence[str] | None = None,
) -> None:
    """The report of run directory ``results`` into ``out`` (see :func:`run_report`).

    ``figure_variants`` (``--figure-variants``) reaches the figures of both reports.
    """
    from ...engine.integrity import check_run
    from ...engine.results import open_run
    from ..lasa_cells import lasa_scenarios
    from ..lasa_report import build_lasa_report
    from ..report import IncompleteRunError, build_report, validate_run

    run = open_run(results)  # FileNotFoundError without meta.json
    lasa = lasa_scenarios(run)
    if not lasa or len(lasa) < len(run.scenarios):
        index = build_report(
            results, out, allow_missing=allow_missing, figure_variants=figure_variants
        )
        print(f"report: {index}")
    if lasa:
        problems = validate_run(check_run(results))  # damaged runs raise here
        if problems and not allow_missing:
            raise IncompleteRunError(
                f"{results} is incomplete: {problems[0]} (rerun the sweep with --resume, "
                "or report what is there with --allow-missing)"
            )
        where = out if len(lasa) == len(run.scenarios) else out / "lasa"
        index = build_lasa_report(results, where, figure_variants=figure_variants)
        print(f"LASA report: {index}")
