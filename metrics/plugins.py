"""Metric plug-ins: the ``dmpbench.metrics`` entry-point group.

An entry point names either a module that registers its metrics on import
(with :func:`dmpbench.metrics.registry.metric`), or a function ``fn(cell) -> value``,
registered under the entry-point name unless importing it already did::

    [project.entry-points."dmpbench.metrics"]
    my_metrics = "my_pkg.metrics"              # module, registers on import
    peak_jerk = "my_pkg.metrics:peak_jerk"     # plain function

Discovery reuses the generic loader :class:`dmpbench.variants.plugins.EntryPointGroup`
and runs lazily, the first time the metric registry is queried.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from ..variants.plugins import EntryPointGroup, PluginError

#: Entry-point group of metric plug-ins.
METRICS_GROUP = "dmpbench.metrics"


def _register_metrics(ep_name: str, obj: Any) -> None:
    from .registry import _METRICS, metric

    if isinstance(obj, ModuleType):
        return  # importing the module registered its metrics
    if not callable(obj):
        raise TypeError(f"entry point must name a module or a function, got {obj!r}")
    if any(m.fn is obj for m in _METRICS.values()):
        return  # already registered by its @metric decorator
    metric(ep_name)(obj)


metric_plugins = EntryPointGroup(METRICS_GROUP, _register_metrics)


def load_metric_plugins() -> list[PluginError]:
    """Register the ``dmpbench.metrics`` entry points (once); return the failures."""
    return metric_plugins.load()
