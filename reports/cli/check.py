"""``dmpbench check``: the conformance suite from the command line, and ``--plugin``.

``dmpbench check NAME ...`` runs :func:`dmpbench.variants.check_variant` on each named
variant (default: all registered ones), prints each report and exits 1 if any
check failed.  Each check runs under its own time limit (``--check-timeout``,
default 30 s; a check over it fails with "timed out after X s" and the next one
runs) and each variant's checks together under ``--timeout`` (default 120 s).
:func:`add_plugin_argument` / :func:`load_plugins` give any subcommand a
repeatable ``--plugin FILE.py`` option that imports module files registering
variants, scenarios or metrics (:func:`dmpbench.plugins.load_plugin_file`),
and report entry-point plug-ins that failed to load.

The command line (:mod:`dmpbench.reports.cli`) lists the command with
:func:`add_arguments` and :func:`run`; this module does not import it.  User
errors are raised as ``ValueError``, which the command line prints as
``dmpbench: error: ...`` (exit code 2).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

#: Exit code when a variant does not conform.
EXIT_NONCONFORMING = 1
#: Default time limit [s] of the conformance checks of one variant (they take about a second).
CHECK_TIMEOUT = 120.0


def _check_limited(name: str, limit: float, check_limit: float) -> Any:
    """``check_variant(name)`` with ``check_limit`` per check and ``limit`` in all.

    Returns None when the variant's checks together ran over ``limit`` (a
    ``limit`` that is not positive and finite is no limit, as before).
    """
    from ...variants import check_variant
    from ...watchdog import TimeLimitExceeded, call_with_time_limit

    try:
        return call_with_time_limit(
            lambda: check_variant(name, check_timeout=check_limit),
            limit if 0 < limit < math.inf else None,
        )
    except TimeLimitExceeded:
        return None


def add_plugin_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--plugin FILE`` (repeatable) to a subcommand's parser."""
    parser.add_argument(
        "--plugin",
        action="append",
        type=Path,
        default=[],
        metavar="FILE",
        help="import a .py file that registers variants/scenarios/metrics (repeatable)",
    )


def load_plugins(args: argparse.Namespace) -> list[str]:
    """Import the ``--plugin`` files and every plug-in layer; return plug-in failures.

    A ``--plugin`` file that cannot be imported is a user error (``ValueError``);
    a broken *installed* plug-in is only reported (one line per plug-in on
    stderr), so that the rest of the suite stays usable.
    """
    from ... import plugins

    for path in getattr(args, "plugin", None) or []:
        try:
            plugins.load_plugin_file(path)
        except (ValueError, ImportError) as exc:
            raise ValueError(str(exc)) from exc
    from ... import variants
    from ...metrics import registry as metric_registry
    from ...scenarios import scenario as scenario_registry

    variants.available()
    scenario_registry.available()
    metric_registry.available()
    errors = [str(e) for e in plugins.plugin_errors()]
    for line in errors:
        print(f"dmpbench: warning: plug-in {line}", file=sys.stderr)
    return errors


def _seconds(text: str) -> float:
    """``argparse`` type of the time limits: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (0 < value < math.inf):
        raise argparse.ArgumentTypeError(
            f"expected a positive, finite number of seconds, got {text}"
        )
    return value


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``dmpbench check``."""
    from ...variants.checks.suite import CHECK_TIME_LIMIT

    p.add_argument("names", nargs="*", metavar="NAME", help="variants to check (default: all)")
    p.add_argument("--quiet", action="store_true", help="print failures and the verdict only")
    p.add_argument(
        "--timeout",
        type=float,
        default=CHECK_TIMEOUT,
        metavar="SECONDS",
        help=f"time limit of each variant's checks together (default {CHECK_TIMEOUT:g} s)",
    )
    p.add_argument(
        "--check-timeout",
        type=_seconds,
        default=CHECK_TIME_LIMIT,
        metavar="SECONDS",
        help="time limit of each check; a check over it fails and the next one runs "
        f"(default {CHECK_TIME_LIMIT:g} s)",
    )
    add_plugin_argument(p)


def run(args: argparse.Namespace) -> int:
    """Execute ``dmpbench check``: 0 if every variant conforms, else :data:`EXIT_NONCONFORMING`."""
    from ... import variants

    load_plugins(args)
    names = args.names or variants.available()
    if not names:
        raise ValueError("no variants registered")
    from ...variants.checks.suite import CHECK_TIME_LIMIT

    limit = float(getattr(args, "timeout", CHECK_TIMEOUT))
    check_limit = float(getattr(args, "check_timeout", CHECK_TIME_LIMIT))
    reports: list[Any] = []
    timed_out: list[str] = []
    for name in names:
        rep = _check_limited(name, limit, check_limit)
        if rep is None:
            timed_out.append(name)
            print(f"{name}: FAIL: the conformance checks did not finish within {limit:g} s "
                  "(a call that never returns; --timeout SECONDS)")  # fmt: skip
        else:
            reports.append(rep)
    for rep in reports:
        print(rep.format(failures_only=args.quiet))
    return 0 if all(r.passed for r in reports) and not timed_out else EXIT_NONCONFORMING
