"""Scenario plug-ins: the ``dmpbench.scenarios`` entry-point group.

An entry point names a :class:`~scenarios.scenario.Scenario`, or a callable
returning one Scenario or an iterable of them::

    [project.entry-points."dmpbench.scenarios"]
    shelf = "my_pkg.scenarios:shelf_scenarios"

Discovery reuses the generic loader :class:`dmpbench.variants.plugins.EntryPointGroup`
and runs lazily, the first time the scenario registry is queried.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from ..variants.plugins import EntryPointGroup, PluginError

#: Entry-point group of scenario plug-ins.
SCENARIOS_GROUP = "dmpbench.scenarios"


def _register_scenarios(ep_name: str, obj: Any) -> None:
    from .scenario import Scenario, register

    if not isinstance(obj, Scenario):
        if not callable(obj):
            raise TypeError(f"entry point must name a Scenario or a callable, got {obj!r}")
        obj = obj()
    items = [obj] if isinstance(obj, Scenario) else list(obj) if isinstance(obj, Iterable) else []
    if not items or not all(isinstance(sc, Scenario) for sc in items):
        raise TypeError(f"entry point '{ep_name}' did not give Scenario objects (got {obj!r})")
    for sc in items:
        register(sc)


scenario_plugins = EntryPointGroup(SCENARIOS_GROUP, _register_scenarios)


def load_scenario_plugins() -> list[PluginError]:
    """Register the ``dmpbench.scenarios`` entry points (once); return the failures."""
    return scenario_plugins.load()
