"""Variant plug-ins: the ``dmpbench.variants`` entry-point group, and the plug-in loader.

The loader itself is :mod:`dmpbench.plugins` (one for every registry); this
module re-exports it for the variant layer and names the variant group::

    [project.entry-points."dmpbench.variants"]
    linear = "dmpbench_linear.variant:LinearInterpolation"   # a Variant subclass

The entry-point name must equal the class's ``name``.  Discovery runs lazily,
the first time the variant registry (:mod:`dmpbench.variants.registry`) is queried.
"""

from __future__ import annotations

from ..plugins import (
    PLUGIN_FILES_ENV,
    EntryPointGroup,
    PluginError,
    PluginWarning,
    load_all,
    load_plugin_file,
    plugin_errors,
    reset,
)
from .registry import VARIANTS, VARIANTS_GROUP

#: The discovery of the ``dmpbench.variants`` group.
variant_plugins: EntryPointGroup = VARIANTS.plugins  # type: ignore[assignment]


def load_variant_plugins() -> list[PluginError]:
    """Register the ``dmpbench.variants`` entry points (once); return the failures."""
    return VARIANTS.load_plugins()


__all__ = [
    "PLUGIN_FILES_ENV",
    "VARIANTS_GROUP",
    "EntryPointGroup",
    "PluginError",
    "PluginWarning",
    "load_all",
    "load_plugin_file",
    "load_variant_plugins",
    "plugin_errors",
    "reset",
    "variant_plugins",
]
