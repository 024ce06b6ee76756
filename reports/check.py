"""``dmpbench check``: the conformance suite from the command line, and ``--plugin``.

``dmpbench check NAME ...`` runs :func:`dmpbench.variants.check_variant` on each named
variant (default: all registered ones), prints each report and exits 1 if any
check failed.  :func:`add_plugin_argument` / :func:`load_plugins` give any
subcommand a repeatable ``--plugin FILE.py`` option that imports module files
registering variants, scenarios or metrics (:func:`dmpbench.plugins.load_plugin_file`),
and report entry-point plug-ins that failed to load.

The command line (:mod:`dmpbench.reports.cli`) lists the command with
:func:`add_arguments` and :func:`run`; this module does not import it.  User
errors are raised as ``ValueError``, which the command line prints as
``dmpbench: error: ...`` (exit code 2).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

#: Exit code when a variant does not conform.
EXIT_NONCONFORMING = 1
#: Default time limit [s] of the conformance checks of one variant (they take about a second).
CHECK_TIMEOUT = 120.0


class _CheckTimeout(BaseException):
    """Raised by the watchdog of :func:`_check_limited` (not an Exception: checks catch those)."""


def _on_alarm(_signum: int, _frame: object) -> None:
    raise _CheckTimeout


def _check_limited(name: str, limit: float) -> Any:
    """``check_variant(name)`` under a ``SIGALRM`` watchdog; None when it ran over ``limit``."""
    import signal

    from ..variants import check_variant

    if not hasattr(signal, "setitimer") or not limit > 0:
        return check_variant(name)
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    try:
        signal.setitimer(signal.ITIMER_REAL, limit)
        try:
            return check_variant(name)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
    except _CheckTimeout:
        return None
    finally:
        signal.signal(signal.SIGALRM, previous)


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
    from .. import plugins

    for path in getattr(args, "plugin", None) or []:
        try:
            plugins.load_plugin_file(path)
        except (ValueError, ImportError) as exc:
            raise ValueError(str(exc)) from exc
    from .. import variants
    from ..metrics import registry as metric_registry
    from ..scenarios import scenario as scenario_registry

    variants.available()
    scenario_registry.available()
    metric_registry.available()
    errors = [str(e) for e in plugins.plugin_errors()]
    for line in errors:
        print(f"dmpbench: warning: plug-in {line}", file=sys.stderr)
    return errors


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``dmpbench check``."""
    p.add_argument("names", nargs="*", metavar="NAME", help="variants to check (default: all)")
    p.add_argument("--quiet", action="store_true", help="print failures and the verdict only")
    p.add_argument(
        "--timeout",
        type=float,
        default=CHECK_TIMEOUT,
        metavar="SECONDS",
        help=f"time limit of each variant's checks (default {CHECK_TIMEOUT:g} s)",
    )
    add_plugin_argument(p)


def run(args: argparse.Namespace) -> int:
    """Execute ``dmpbench check``: 0 if every variant conforms, else :data:`EXIT_NONCONFORMING`."""
    from .. import variants

    load_plugins(args)
    names = args.names or variants.available()
    if not names:
        raise ValueError("no variants registered")
    limit = float(getattr(args, "timeout", CHECK_TIMEOUT))
    reports: list[Any] = []
    timed_out: list[str] = []
    for name in names:
        rep = _check_limited(name, limit)
        if rep is None:
            timed_out.append(name)
            print(f"{name}: FAIL: the conformance checks did not finish within {limit:g} s "
                  "(a call that never returns; --timeout SECONDS)")  # fmt: skip
        else:
            reports.append(rep)
    for rep in reports:
        if args.quiet:
            lines = rep.format().splitlines()
            fails = [ln for ln in lines[1:-1] if ln.lstrip().startswith("FAIL")]
            print("\n".join([lines[0], *fails, lines[-1]]))
        else:
            print(rep.format())
    return 0 if all(r.passed for r in reports) and not timed_out else EXIT_NONCONFORMING
