"""What the ``dmpbench`` subcommands share: the user error, name selection, the sweep.

The command modules (:mod:`dmpbench.reports.cli.run_report`,
:mod:`dmpbench.reports.cli.listing`, :mod:`dmpbench.reports.cli.reproduce`) import
this module, never :mod:`dmpbench.reports.cli`, which imports them.
"""

from __future__ import annotations

import argparse
import difflib
import fnmatch
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from dmpbench import blas

#: Exit code of usage and input errors.
EXIT_USAGE = 2
#: Exit code of a sweep in which cells failed or timed out (without ``--allow-failed``).
EXIT_FAILED_CELLS = 1


class CLIError(Exception):
    """A user error: printed without traceback, exit code 2."""


def load_registries() -> None:
    """Import the packages whose import registers variants, scenarios and metrics."""


#: Characters that make a ``--scenario`` word a glob pattern (:mod:`fnmatch`).
GLOB_CHARS = frozenset("*?[")
#: How many of the closest names an error about an unknown name suggests.
CLOSEST = 5


def closest(name: str, choices: Sequence[str], what: str) -> str:
    """``unknown <what> '<name>'`` with the closest of ``choices`` (never all of them)."""
    pattern = "".join(c for c in name if c not in GLOB_CHARS)
    near = difflib.get_close_matches(pattern, list(choices), n=CLOSEST, cutoff=0.5)
    hint = f"; closest: {', '.join(near)}" if near else ""
    return f"unknown {what} '{name}'{hint} ({len(choices)} known; dmpbench list shows them)"


def match_scenarios(word: str) -> list[str]:
    """The scenarios ``word`` names: itself, or every match of a glob (``'lasa_Angle_*'``).

    Raises
    ------
    ValueError
        If no scenario has the name or matches the pattern; the message lists the
        closest names (:func:`closest`), not every scenario.
    """
    from ...scenarios import scenario as sc

    if GLOB_CHARS.isdisjoint(word):
        try:
            sc.get(word)
        except ValueError:
            raise ValueError(closest(word, sc.available(), "scenario")) from None
        return [word]
    found = fnmatch.filter(sc.available(), word)
    if not found:
        raise ValueError(closest(word, sc.available(), "scenario").replace("unknown", "no", 1))
    return found


def parse_shapes(words: Sequence[str] | None) -> list[str]:
    """The LASA shapes of ``--shapes Angle,Sine`` (repeatable), checked against the dataset.

    Raises
    ------
    CLIError
        Naming an unknown shape and the closest known ones.
    """
    from ...scenarios import lasa

    shapes = [p.strip() for w in words or () for p in w.split(",") if p.strip()]
    if not shapes:
        return []
    try:
        known = lasa.shapes()
    except ImportError as exc:
        raise CLIError(f"--shapes: {exc}") from None
    for shape in shapes:
        if shape not in known:
            raise CLIError(closest(shape, known, "LASA shape"))
    return list(dict.fromkeys(shapes))


def keep_shapes(names: Sequence[str], shapes: Sequence[str]) -> list[str]:
    """``names`` without the LASA scenarios of other shapes than ``shapes`` (all: no shapes).

    Scenarios of other suites stay.  An empty result of LASA scenarios is an error.
    """
    from ...scenarios import lasa
    from ...scenarios import scenario as sc
    from ...scenarios.paper import SUITE_TAG

    if not shapes:
        return list(names)
    kept = []
    n_lasa = 0
    for name in names:
        extras = sc.get(name).extras
        if lasa.SUITE not in (extras.get(SUITE_TAG) or ()):
            kept.append(name)
        elif extras.get("shape") in shapes:
            kept.append(name)
            n_lasa += 1
    if not n_lasa:
        raise CLIError(f"--shapes {','.join(shapes)}: none of the chosen scenarios is of them")
    return kept


def select_scenarios(args: argparse.Namespace) -> list[str]:
    """The scenarios of ``--suite`` and ``--scenario`` (names or globs), in order, without
    repeats; ``--shapes`` keeps the LASA scenarios of those shapes (alone: the ``lasa``
    suite's)."""
    from ...scenarios import scenario as sc

    shapes = parse_shapes(getattr(args, "shapes", None))
    names: list[str] = []
    for suite in args.suite or []:
        names += sc.suite(suite)
    for word in args.scenario or []:
        names += match_scenarios(word)
    if not names and shapes:
        names = sc.suite("lasa")
    if not names:
        raise CLIError("choose scenarios with --suite NAME or --scenario NAME ...")
    return keep_shapes(list(dict.fromkeys(names)), shapes)


def select_variants(args: argparse.Namespace) -> list[str]:
    """The variants of ``--variant`` (default: every registered one), without repeats."""
    from ... import variants

    names = args.variant or variants.available()
    for name in names:
        try:
            variants.get(name)
        except ValueError:
            raise ValueError(closest(name, variants.available(), "variant")) from None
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
    if note := blas.mismatch():
        print(f"warning: {note}", file=sys.stderr)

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
