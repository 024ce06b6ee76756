"""The one plug-in loader: entry-point groups, discovered lazily once, and plug-in files.

Third-party packages extend dmpbench through entry-point groups, one per
registry (see :mod:`dmpbench.registry` and ``docs/plugins.md``)::

    [project.entry-points."dmpbench.variants"]
    linear = "dmpbench_linear.variant:LinearInterpolation"   # a Variant subclass
    [project.entry-points."dmpbench.scenarios"]
    mine = "my_pkg.scenarios:SCENARIO"                        # a Scenario or a callable
    [project.entry-points."dmpbench.metrics"]
    mine = "my_pkg.metrics"                                   # a module or a function

An :class:`EntryPointGroup` is discovered once, lazily, the first time its
registry is asked what it contains.  A broken plug-in (import error, wrong
object, name clash) does not take the suite down: the error is recorded as a
:class:`PluginError` (see :func:`plugin_errors`) and emitted as a
:class:`PluginWarning`.

:func:`load_plugin_file` imports a module file that registers variants,
scenarios or metrics without packaging it (``dmpbench run --plugin file.py``).
The files loaded are listed in the environment variable :data:`PLUGIN_FILES_ENV`,
so that the worker processes of a parallel sweep load them too.

This module is at the bottom of the package: it imports no layer.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from types import ModuleType
from typing import Any

#: Plug-in files loaded so far (``os.pathsep``-separated).  :func:`load_plugin_file`
#: sets it so that worker processes of a parallel sweep, which inherit the
#: environment, load the same files on their first registry lookup.
PLUGIN_FILES_ENV = "DMPBENCH_PLUGIN_FILES"


class PluginWarning(UserWarning):
    """Emitted once per plug-in that failed to load."""


@dataclass(frozen=True)
class PluginError:
    """A plug-in that could not be loaded.

    Attributes
    ----------
    group : str
        Entry-point group (e.g. ``"dmpbench.variants"``), or ``"file"`` for a
        plug-in file named in :data:`PLUGIN_FILES_ENV`.
    name : str
        Entry-point name (the file name for files).
    target : str
        What the entry point points at (``"package.module:attr"``), or the path.
    error : str
        The exception, as ``"Type: message"``.
    """

    group: str
    name: str
    target: str
    error: str

    def __str__(self) -> str:
        return f"{self.group}: '{self.name}' ({self.target}) failed: {self.error}"


#: ``handler(entry_point_name, loaded_object)``: registers the object, raises if unacceptable.
Handler = Callable[[str, Any], None]


class EntryPointGroup:
    """Lazy, once-only discovery of one entry-point group.

    Parameters
    ----------
    group : str
        The entry-point group name.
    handler : callable
        ``handler(entry_point_name, loaded_object)`` registers the object; it
        raises (any exception) when the object is not acceptable.

    Notes
    -----
    :meth:`load` is re-entrant: a plug-in that asks a registry for its
    contents while being imported does not trigger a second discovery.
    Creating a group makes it known to :func:`load_all`, :func:`plugin_errors`
    and :func:`reset`; :meth:`close` forgets it again.
    """

    def __init__(self, group: str, handler: Handler) -> None:
        self.group = group
        self._handler = handler
        self._loaded = False
        self._errors: list[PluginError] = []
        _GROUPS[group] = self

    @property
    def errors(self) -> list[PluginError]:
        """Plug-ins of this group that failed to load (after :meth:`load`)."""
        return list(self._errors)

    def load(self) -> list[PluginError]:
        """Discover and register the group's entry points (only the first call does work).

        Returns
        -------
        list of PluginError
            The plug-ins that failed.
        """
        if self._loaded:
            return self.errors
        self._loaded = True
        _load_env_files()
        for ep in _entry_points(self.group):
            try:
                obj = ep.load()
                self._handler(ep.name, obj)
            except Exception as exc:  # a broken plug-in must not take the suite down
                err = PluginError(self.group, ep.name, ep.value, f"{type(exc).__name__}: {exc}")
                self._errors.append(err)
                warnings.warn(str(err), PluginWarning, stacklevel=2)
        return self.errors

    def reset(self) -> None:
        """Forget the discovery so the next :meth:`load` runs again (tests, new installs)."""
        self._loaded = False
        self._errors = []

    def close(self) -> None:
        """Unlist the group from :func:`load_all`, :func:`plugin_errors` and :func:`reset`."""
        if _GROUPS.get(self.group) is self:
            del _GROUPS[self.group]


_GROUPS: dict[str, EntryPointGroup] = {}


def _entry_points(group: str) -> list[EntryPoint]:
    """Entry points of ``group``, de-duplicated (a distribution on sys.path twice lists twice)."""
    seen: set[tuple[str, str]] = set()
    out: list[EntryPoint] = []
    for ep in sorted(entry_points(group=group), key=lambda e: e.name):
        if (ep.name, ep.value) not in seen:
            seen.add((ep.name, ep.value))
            out.append(ep)
    return out


def plugin_errors() -> list[PluginError]:
    """Every plug-in failure recorded so far, over all groups that have been loaded."""
    return _FILE_ERRORS + [err for g in _GROUPS.values() for err in g.errors]


def load_all() -> list[PluginError]:
    """Discover every plug-in group whose registry has been created; return all failures."""
    for g in list(_GROUPS.values()):
        g.load()
    return plugin_errors()


def reset() -> None:
    """Make every group rediscover its entry points on next use."""
    _FILE_ERRORS.clear()
    for g in _GROUPS.values():
        g.reset()


# --------------------------------------------------------------------------- #
# module files
# --------------------------------------------------------------------------- #
_FILES: dict[Path, ModuleType] = {}
_FILE_ERRORS: list[PluginError] = []


def _load_env_files() -> None:
    """Load the files named in :data:`PLUGIN_FILES_ENV` (a parent process loaded them)."""
    for entry in os.environ.get(PLUGIN_FILES_ENV, "").split(os.pathsep):
        if not entry or Path(entry) in _FILES:
            continue
        try:
            load_plugin_file(entry)
        except Exception as exc:
            err = PluginError("file", Path(entry).name, entry, f"{type(exc).__name__}: {exc}")
            if err not in _FILE_ERRORS:
                _FILE_ERRORS.append(err)
                warnings.warn(str(err), PluginWarning, stacklevel=3)


def load_plugin_file(path: str | Path) -> ModuleType:
    """Import the Python file ``path`` so that it registers its variants, scenarios, metrics.

    The module is imported under a private name (``dmpbench_plugin_<stem>_<hash>``)
    and kept in ``sys.modules``; loading the same file twice returns the module
    imported the first time.  The resolved path is appended to the environment
    variable :data:`PLUGIN_FILES_ENV`, so that child processes (the workers of
    ``dmpbench run --jobs N``) load it too, under the same module name.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.py`` file.

    Returns
    -------
    types.ModuleType
        The imported module.

    Raises
    ------
    ValueError
        If the file does not exist or is not a ``.py`` file.
    ImportError
        If executing the module raises; the message names the file and the
        original error (chained).
    """
    p = Path(path).expanduser().resolve()
    if p in _FILES:
        return _FILES[p]
    if not p.is_file():
        raise ValueError(f"plug-in file '{path}' does not exist")
    if p.suffix != ".py":
        raise ValueError(f"plug-in file '{path}' is not a .py file")
    digest = hashlib.sha1(str(p).encode()).hexdigest()[:8]
    mod_name = f"dmpbench_plugin_{p.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(mod_name, p)
    if spec is None or spec.loader is None:  # pragma: no cover - .py files always have a loader
        raise ImportError(f"cannot import plug-in file '{path}'")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[mod_name]
        raise ImportError(
            f"plug-in file '{path}' failed: {type(exc).__name__}: {exc}", path=str(p)
        ) from exc
    _FILES[p] = module
    listed = os.environ.get(PLUGIN_FILES_ENV, "")
    if str(p) not in listed.split(os.pathsep):
        os.environ[PLUGIN_FILES_ENV] = os.pathsep.join(x for x in (listed, str(p)) if x)
    return module
