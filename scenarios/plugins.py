"""Scenario plug-ins: the ``dmpbench.scenarios`` entry-point group.

An entry point names a :class:`~dmpbench.scenarios.scenario.Scenario`, or a
callable returning one Scenario or an iterable of them::

    [project.entry-points."dmpbench.scenarios"]
    shelf = "my_pkg.scenarios:shelf_scenarios"

The group belongs to the scenario registry
(:data:`dmpbench.scenarios.scenario.SCENARIOS`, a :class:`dmpbench.registry.Registry`)
and is discovered lazily, with the one loader :mod:`dmpbench.plugins`, the
first time the registry is queried.  This module names it for the layer.
"""

from __future__ import annotations

from ..plugins import EntryPointGroup, PluginError
from .scenario import SCENARIOS, SCENARIOS_GROUP

#: The discovery of the ``dmpbench.scenarios`` group.
scenario_plugins: EntryPointGroup = SCENARIOS.plugins  # type: ignore[assignment]


def load_scenario_plugins() -> list[PluginError]:
    """Register the ``dmpbench.scenarios`` entry points (once); return the failures."""
    return SCENARIOS.load_plugins()


__all__ = ["SCENARIOS_GROUP", "load_scenario_plugins", "scenario_plugins"]
