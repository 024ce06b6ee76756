"""What the ``dmpbench`` subcommands share: the user error, name selection, the sweep.

The command modules (:mod:`dmpbench.reports.cli.run_report`,
:mod:`dmpbench.reports.cli.listing`, :mod:`dmpbench.reports.cli.reproduce`) import
this module, never :mod:`dmpbench.reports.cli`, which imports them.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

#: Exit code of usage and input errors.
EXIT_USAGE = 2
#: Exit code of a sweep in which cells failed or timed out (without ``--allow-failed``).
EXIT_FAILED_CELLS = 1


class CLIError(Exception):
    """A user error: printed without traceback, exit code 2."""


def load_registries() -> None:
    """Import the packages whose import registers variants, scenarios and metrics."""


def select_scenarios(args: argparse.Namespace) -> list[str]:
    """The scenarios of ``--suite`` and ``--scenario``, in order, without repeats."""
    from ...scenarios import scenario as sc

    names: list[str] = []
    for suite in args.suite or []:
        names += sc.suite(suite)
    for name in args.scenario or []:
        sc.get(name)
        names.append(name)
    if not names:
        raise CLIError("choose scenarios with --suite NAME or --scenario NAME ...")
    return list(dict.fromkeys(names))


def select_variants(args: argparse.Namespace) -> list[str]:
    """The variants of ``--variant`` (default: every registered one), without repeats."""
    from ... import variants

    names = args.variant or variants.available()
    for name in names:
        variants.get(name)
    return list(dict.fromkeys(names))


def sweep(
    scenario_names: list[str],
    variant_names: list[str],
    out: Path,
    jobs: int,
    resume: bool,
    progress: bool = True,
    executor: str = "local",
    scheduler: str | None = None,
    metric_names: list[str] | None = None,
    overwrite: bool = False,
    cell_timeout: float | None = None,
    allow_failed: bool = False,
    command: list[str] | None = None,
) -> int:
    """Run ``scenario_names`` x ``variant_names`` into ``out``; report failed cells on stderr.

    Returns :data:`EXIT_FAILED_CELLS` when cells failed or timed out and not
    ``allow_failed``, else 0.  ``command`` is recorded in the run history
    (default ``sys.argv``).
    """
    from functools import partial

    from ...engine.executors import make_executor
    from ...engine.sweep import FAILED_STATUSES, run_sweep
    from ...metrics.registry import available, evaluate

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
            overwrite=overwrite,
            cell_timeout=cell_timeout,
            command=command,
        )
    finally:
        pool.close()
    failed = [r for r in records if r["status"] in FAILED_STATUSES]
    for r in failed:
        what = "timed out" if r["status"] == "timed_out" else "failed"
        print(
            f"dmpbench: cell {r['scenario']} x {r['variant']} {what}: {r['note']}",
            file=sys.stderr,
        )
    if not failed:
        return 0
    accepted = " (accepted: --allow-failed)" if allow_failed else " (--allow-failed accepts them)"
    print(
        f"dmpbench: {len(failed)} of {len(records)} cells failed or timed out{accepted}",
        file=sys.stderr,
    )
    return 0 if allow_failed else EXIT_FAILED_CELLS


def positive_seconds(text: str) -> float:
    """``argparse`` type of ``--cell-timeout``: a positive number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(
            f"expected a positive, finite number of seconds, got {text}"
        )
    return value


def positive_int(text: str) -> int:
    """``argparse`` type of ``--jobs``: a positive integer or -1 (all cores)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(f"expected a positive integer or -1, got {value}")
    return value
