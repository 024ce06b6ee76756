"""The metrics a suite declares: what ``dmpbench run --suite`` and ``reproduce`` evaluate.

Each built-in suite evaluates a declared list of metrics per cell
(:data:`SUITE_METRICS`): ``paper`` and ``pose`` every metric but the
perturbation ones (they need a scenario with a plant), ``lasa`` the list in
``scenarios/data/lasa.toml``, ``perturbation`` the perturbation metrics
(docs/method-metrics.md §7).  ``dmpbench run`` evaluates the declared lists of
the suites it runs, unless ``--metric`` names the metrics or ``--scenario``
adds scenarios (then every registered metric, as a suite without a
declaration gets).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from .common import CLIError, closest


def general_metrics() -> list[str]:
    """Every metric but the perturbation ones (they need a scenario with a plant)."""
    from ...metrics.perturbation import PREFIX
    from ...metrics.registry import available

    return [m for m in available() if not m.startswith(PREFIX)]


def perturbation_metrics() -> list[str]:
    """The perturbation metrics (docs/method-metrics.md §7)."""
    from ...metrics.perturbation import PREFIX
    from ...metrics.registry import available

    return [m for m in available() if m.startswith(PREFIX)]


def lasa_metrics() -> list[str]:
    """The metrics of ``scenarios/data/lasa.toml``, in its order."""
    from ...scenarios.lasa import grid_config

    return [str(m) for m in grid_config()["metrics"]]


#: The metric list each built-in suite declares; a suite not listed here evaluates every
#: registered metric.
SUITE_METRICS: dict[str, Callable[[], list[str]]] = {
    "paper": general_metrics,
    "pose": general_metrics,
    "lasa": lasa_metrics,
    "perturbation": perturbation_metrics,
}


def suite_metrics(suites: Sequence[str]) -> list[str] | None:
    """The metrics evaluated on the cells of ``suites``.

    Returns
    -------
    list of str or None
        The suites' declared lists (:data:`SUITE_METRICS`) joined in order,
        without repeats; None (every registered metric) when there is no
        suite or one of them declares no list.
    """
    names: list[str] = []
    for suite in suites:
        declared = SUITE_METRICS.get(suite)
        if declared is None:
            return None
        names += declared()
    return list(dict.fromkeys(names)) or None


def add_metric_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--metric`` (the metrics a sweep evaluates)."""
    p.add_argument(
        "--metric",
        nargs="+",
        metavar="NAME",
        help="metrics to evaluate (a b, or a,b; default: those the --suite declares, "
        "every metric with --scenario)",
    )


def select_metrics(args: argparse.Namespace) -> list[str] | None:
    """The metrics ``dmpbench run`` evaluates: ``--metric``, else :func:`suite_metrics` of the
    ``--suite`` (``lasa`` for ``--shapes`` alone), else (``--scenario``) None, every metric.

    Raises
    ------
    CLIError
        For a ``--metric`` name that is not registered (with the closest ones).
    """
    from ...metrics.registry import available

    words = getattr(args, "metric", None)
    if words:
        names = [p.strip() for w in words for p in w.split(",") if p.strip()]
        known = available()
        for name in names:
            if name not in known:
                raise CLIError(closest(name, known, "metric"))
        if not names:
            raise CLIError("--metric: no metric named")
        return list(dict.fromkeys(names))
    if getattr(args, "scenario", None):
        return None
    suites = list(args.suite or [])
    if not suites and getattr(args, "shapes", None):
        suites = ["lasa"]
    return suite_metrics(suites)
