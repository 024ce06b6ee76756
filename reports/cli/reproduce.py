"""The ``dmpbench reproduce`` subcommand: its suites (:data:`REPRODUCTIONS`) and how they run."""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ...source import committed_results_dir
from .check import add_plugin_argument, load_plugins
from .common import CLIError, keep_shapes, load_registries, parse_shapes, positive_int, sweep
from .run_report import add_figure_variants_argument
from .suite_metrics import SUITE_METRICS


def paper_variants() -> list[str]:
    """The variants ``reproduce`` runs: every registered position-space variant.

    The paper's figures are position trajectories; variants declaring the
    ``orientation`` capability work on poses and are left out.  Capabilities and
    ``requires`` are read from an instance with the default parameters
    (:func:`~dmpbench.variants.configured`), as ``dmpbench list`` reads them.
    """
    from ... import variants

    return [
        v for v in variants.available() if "orientation" not in variants.configured(v).capabilities
    ]


def suite_variants(scenario_names: Sequence[str]) -> list[str]:
    """The :func:`paper_variants` that can run at least one of ``scenario_names``.

    A variant whose ``requires`` (scenario features it cannot run without, e.g.
    the MPC variants' ``kinematic_limits``) no scenario offers is left out
    rather than filling the report with not-applicable cells.
    """
    from ... import variants
    from ...scenarios import scenario as sc

    offered = [sc.get(name).capabilities for name in scenario_names]
    return [
        v
        for v in paper_variants()
        if any(variants.configured(v).requires <= caps for caps in offered)
    ]


def pose_variants(_scenario_names: Sequence[str]) -> list[str]:
    """The variants that work on poses (declare ``orientation``)."""
    from ... import variants

    return [v for v in variants.available() if "orientation" in variants.configured(v).capabilities]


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
        ``"module:function"`` building the report: ``function(run_dir, out_dir) -> index``;
        with ``--figure-variants``, ``function(run_dir, out_dir, figure_variants=[...])``.
    figures : bool
        Whether that report draws figures (and so takes ``--figure-variants``).
    """

    suite: str
    results: str
    variants: Callable[[Sequence[str]], list[str]]
    metrics: Callable[[], list[str] | None]
    report: str
    figures: bool = True

    def build_report(
        self, run_dir: Path, out_dir: Path, figure_variants: Sequence[str] | None = None
    ) -> Path:
        """Write the report of ``run_dir`` into ``out_dir``; return its index.

        Raises
        ------
        ValueError
            If ``figure_variants`` are given for a report without figures.
        """
        if figure_variants and not self.figures:
            raise ValueError(
                f"--figure-variants: the {self.suite} report draws no figures (it is tables only)"
            )
        module, _, fn = self.report.partition(":")
        build = getattr(importlib.import_module(module), fn)
        if figure_variants:
            return Path(build(run_dir, out_dir, figure_variants=list(figure_variants)))
        return Path(build(run_dir, out_dir))


#: The suites ``reproduce`` knows, each with the metrics its suite declares
#: (:data:`~dmpbench.reports.cli.suite_metrics.SUITE_METRICS`, which ``run --suite``
#: evaluates too).  ``paper``: every position variant, every metric but the
#: perturbation ones; ``lasa``: the variants that apply, the metrics of ``lasa.toml``;
#: ``perturbation``: the variants that apply, the perturbation metrics
#: (docs/method-metrics.md §7).
REPRODUCTIONS: dict[str, Reproduction] = {
    "paper": Reproduction(
        "paper",
        "paper",
        lambda _names: paper_variants(),
        SUITE_METRICS["paper"],
        "dmpbench.reports.report:build_report",
    ),
    "pose": Reproduction(
        "pose",
        "pose",
        pose_variants,
        SUITE_METRICS["pose"],
        "dmpbench.reports.report:build_report",
    ),
    "lasa": Reproduction(
        "lasa",
        "lasa",
        suite_variants,
        SUITE_METRICS["lasa"],
        "dmpbench.reports.lasa_report:build_lasa_report",
    ),
    "perturbation": Reproduction(
        "perturbation",
        "perturbation",
        suite_variants,
        SUITE_METRICS["perturbation"],
        "dmpbench.reports.perturbation_report:build_perturbation_report",
        figures=False,
    ),
}


def reproduce_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``dmpbench reproduce``."""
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
        type=positive_int,
        default=min(2, os.cpu_count() or 1),
        metavar="N",
        help="parallel worker processes (default: 2)",
    )
    p.add_argument(
        "--shapes",
        action="append",
        metavar="A,B",
        help="with --suite lasa: only these LASA shapes, e.g. Angle,Sine",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_figure_variants_argument(p)
    add_plugin_argument(p)


def run_reproduce(args: argparse.Namespace) -> int:
    """Run a :data:`REPRODUCTIONS` suite (default ``paper``) and write its report."""
    repro = REPRODUCTIONS.get(args.suite)
    if repro is None:
        raise CLIError(
            f"unknown suite '{args.suite}' for reproduce; choose from {', '.join(REPRODUCTIONS)}"
        )
    if args.figure_variants and not repro.figures:  # before the sweep, not after it
        raise CLIError(
            f"--figure-variants: the {repro.suite} report draws no figures (it is tables only)"
        )
    load_registries()
    load_plugins(args)
    from ...scenarios import scenario as sc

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
        names = keep_shapes(sc.suite(repro.suite), parse_shapes(args.shapes))
        code = sweep(
            names,
            repro.variants(names),
            run_dir,
            args.jobs,
            False,
            progress=not args.quiet,
            metric_names=repro.metrics(),
            overwrite=True,  # --keep-run: a run directory of an earlier reproduce is replaced
        )
        t_report = time.perf_counter()
        index = repro.build_report(run_dir, out, args.figure_variants)
        t_report = time.perf_counter() - t_report
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"report: {index} ({time.perf_counter() - t0:.1f} s; the report {t_report:.1f} s)")
    return code
