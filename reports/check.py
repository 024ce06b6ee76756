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

#: Exit code when a variant does not conform.
EXIT_NONCONFORMING = 1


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
    add_plugin_argument(p)


def run(args: argparse.Namespace) -> int:
    """Execute ``dmpbench check``: 0 if every variant conforms, else :data:`EXIT_NONCONFORMING`."""
    from .. import variants
    from ..variants import check_variant

    load_plugins(args)
    names = args.names or variants.available()
    if not names:
        raise ValueError("no variants registered")
    reports = [check_variant(name) for name in names]
    for rep in reports:
        if args.quiet:
            lines = rep.format().splitlines()
            fails = [ln for ln in lines[1:-1] if ln.lstrip().startswith("FAIL")]
            print("\n".join([lines[0], *fails, lines[-1]]))
        else:
            print(rep.format())
    return 0 if all(r.passed for r in reports) else EXIT_NONCONFORMING
