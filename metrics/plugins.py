"""Metric plug-ins: the ``dmpbench.metrics`` entry-point group.

An entry point names either a module that registers its metrics on import
(with :func:`dmpbench.metrics.registry.metric`, which also declares units,
direction and timing), or a function ``fn(cell) -> value``, registered under the
entry-point name with the default declaration (no units, lower is better, not a
timing) unless importing it already registered it::

    [project.entry-points."dmpbench.metrics"]
    my_metrics = "my_pkg.metrics"              # module, registers on import
    peak_jerk = "my_pkg.metrics:peak_jerk"     # plain function

The group belongs to the metric registry (:data:`dmpbench.metrics.registry.METRICS`)
and is discovered lazily, with the one loader :mod:`dmpbench.plugins`, the first
time the registry is queried.  This module names it for the layer.
"""

from __future__ import annotations

from ..plugins import EntryPointGroup, PluginError
from .registry import METRICS, METRICS_GROUP

#: The discovery of the ``dmpbench.metrics`` group.
metric_plugins: EntryPointGroup = METRICS.plugins  # type: ignore[assignment]


def load_metric_plugins() -> list[PluginError]:
    """Register the ``dmpbench.metrics`` entry points (once); return the failures."""
    return METRICS.load_plugins()


__all__ = ["METRICS_GROUP", "load_metric_plugins", "metric_plugins"]
