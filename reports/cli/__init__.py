"""The ``dmpbench`` command line.

This module is the one place that wires the command line: it lists every
subcommand (:data:`BUILTIN_COMMANDS`) and builds the parser (:func:`build_parser`).
A :class:`Command` is a name, a one-line help, a function adding its arguments
to an ``argparse`` sub-parser and a function running it; the modules
implementing commands (:mod:`dmpbench.reports.cli.run_report` for ``run`` and
``report``, :mod:`dmpbench.reports.cli.listing`, :mod:`dmpbench.reports.cli.reproduce`,
:mod:`dmpbench.reports.cli.check`, :mod:`dmpbench.reports.compare_summary`) export those two
functions and do not import this module; what they share is in
:mod:`dmpbench.reports.cli.common`.  Commands live in :data:`COMMANDS`, a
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
import os
import sys
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass

from ...registry import Registry
from . import check
from .common import EXIT_USAGE, CLIError
from .listing import LIST_SUITE_LIMIT, list_arguments, run_list
from .reproduce import (
    REPRODUCTIONS,
    Reproduction,
    paper_variants,
    pose_variants,
    reproduce_arguments,
    run_reproduce,
    suite_variants,
)
from .run_report import report_arguments, run_arguments, run_report, run_run

# The variants work on tiny matrices (N ~ 30): BLAS threads only add overhead and
# oversubscribe the cores that the sweep's worker processes use.  Set before numpy
# is imported; a value the user exported wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

#: Set (to anything) to get the traceback of an error instead of ``dmpbench: error: ...``.
DEBUG_ENV = "DMPBENCH_DEBUG"

#: The public names; the commands' own are re-exported from their modules.
__all__ = [
    "BUILTIN_COMMANDS",
    "COMMANDS",
    "DEBUG_ENV",
    "EXIT_USAGE",
    "LIST_SUITE_LIMIT",
    "REPRODUCTIONS",
    "CLIError",
    "Command",
    "Reproduction",
    "build_parser",
    "commands",
    "main",
    "paper_variants",
    "pose_variants",
    "register_command",
    "suite_variants",
]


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
# built-in commands (implemented in run_report, listing, reproduce, check, compare)
# --------------------------------------------------------------------------- #
def _compile_args(p: argparse.ArgumentParser) -> None:
    """``dmpbench compile`` takes no arguments."""


def _compile(args: argparse.Namespace) -> int:
    import time

    from ...variants.compiled.jit import repair_active_cache

    t0 = time.perf_counter()
    repaired = repair_active_cache()  # before any compiled code is loaded
    if repaired is not None:
        for damage in repaired.damaged:
            print(f"  removed a damaged cache file: {damage}")
    from ...engine.compile import compile_variants

    for what, seconds in compile_variants():
        print(f"  {what}: {seconds:.1f} s")
    print(f"compiled variants loaded or compiled in {time.perf_counter() - t0:.1f} s")
    return 0


def _compare_args(p: argparse.ArgumentParser) -> None:
    from .. import compare_summary  # pandas: only when the parser is built

    compare_summary.add_arguments(p)


def _compare(args: argparse.Namespace) -> int:
    from .. import compare_summary

    return compare_summary.run(args)


def _bench_args(p: argparse.ArgumentParser) -> None:
    from ...bench import cli as bench_cli

    bench_cli.add_arguments(p)


def _bench(args: argparse.Namespace) -> int:
    from ...bench import cli as bench_cli

    return bench_cli.run(args)


#: Every subcommand of ``dmpbench``, in the order of ``dmpbench --help``.
BUILTIN_COMMANDS: tuple[Command, ...] = (
    Command("run", "run scenarios x variants into a results directory", run_arguments, run_run),
    Command("list", "list variants, scenarios, suites and metrics", list_arguments, run_list),
    Command(
        "report",
        "tables, figures and index.md from a results directory",
        report_arguments,
        run_report,
    ),
    Command(
        "reproduce",
        "run the paper suite (or --suite lasa) with the position variants, write its report",
        reproduce_arguments,
        run_reproduce,
    ),
    Command(
        "check",
        "check variants against the Variant contract (conformance)",
        check.add_arguments,
        check.run,
    ),
    Command(
        "compare",
        "compare two run directories (or two variants) per variant x metric",
        _compare_args,
        _compare,
    ),
    Command(
        "compile",
        "compile the built-in variants' control cycles once (into the on-disk machine-code cache)",
        _compile_args,
        _compile,
    ),
    Command(
        "bench",
        "count the benchmarks' instructions under callgrind; gate them against a baseline",
        _bench_args,
        _bench,
    ),
)
for _cmd in BUILTIN_COMMANDS:
    register_command(_cmd)


# --------------------------------------------------------------------------- #
# entry point
# --------------------------------------------------------------------------- #
def build_parser(with_arguments: Collection[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand.

    Parameters
    ----------
    with_arguments : collection of str, optional
        The subcommands whose own arguments are added (default: all).  :func:`main` adds
        only those of the subcommand typed, so that ``dmpbench --help`` imports no
        command module (``compare``'s arguments import the metrics, the scenarios and
        through them compiled code).
    """
    parser = argparse.ArgumentParser(
        prog="dmpbench",
        description="Benchmark DMP variants on generalization scenarios (DMP++ paper grid).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for cmd in commands():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        if with_arguments is None or cmd.name in with_arguments:
            cmd.add_arguments(p)
        p.set_defaults(run_command=cmd.run)
    return parser


def _typed_command(argv: Sequence[str]) -> list[str]:
    """The subcommand named in ``argv`` (its first word not starting with ``-``), if any."""
    names = {cmd.name for cmd in commands()}
    first = next((a for a in argv if not a.startswith("-")), None)
    return [first] if first in names else []


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``dmpbench`` with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    typed = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(with_arguments=_typed_command(typed))
    args = parser.parse_args(argv)
    # the command as typed, for the run history of `dmpbench run` (meta.json)
    args.command_line = ["dmpbench", *(sys.argv[1:] if argv is None else argv)]
    try:
        return int(args.run_command(args) or 0)
    except (CLIError, ValueError, KeyError, OSError) as exc:  # OSError: a file, full disk
        if os.environ.get(DEBUG_ENV):  # the traceback, to tell a bug from a user error
            raise
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"dmpbench: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(
            "dmpbench: interrupted (finished cells are kept; rerun with --resume)", file=sys.stderr
        )
        return 130
