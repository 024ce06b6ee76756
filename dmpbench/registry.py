"""The one registry type shared by variants, scenarios, metrics and CLI commands.

A :class:`Registry` maps names to objects (variant classes, scenarios, metric
records, subcommands) with one clash rule and one plug-in loader:

* **Clash rule.**  Registering the same object again, or the same definition
  (:func:`same_definition`: a class or function of the same module and
  qualified name -- a module reload -- or an equal data object), replaces the
  entry silently.  A different object under a taken name raises
  :class:`ValueError` naming both, so a plug-in cannot silently change what
  reports are built on.
* **Lazy sources.**  A lookup that misses, and :meth:`Registry.available`, first
  run the registry's sources (:meth:`Registry.add_source`, e.g. a large
  data-driven scenario grid) and then discover its entry-point group once
  (:class:`dmpbench.plugins.EntryPointGroup`; broken plug-ins are recorded
  and warned about, not fatal).

This module imports no layer; the layers create their registries from it.
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import fields, is_dataclass
from typing import Any, Generic, TypeVar

from .plugins import EntryPointGroup, PluginError

T = TypeVar("T")

#: ``from_entry_point(entry_point_name, loaded_object) -> objects to register``.
FromEntryPoint = Callable[[str, Any], Iterable[Any]]


def qualified_name(obj: object) -> str | None:
    """``module.qualname`` of a class or function, None for other objects."""
    if inspect.isclass(obj) or inspect.isfunction(obj) or inspect.ismethod(obj):
        return f"{obj.__module__}.{obj.__qualname__}"
    return None


def describe(obj: object) -> str:
    """How clash messages name ``obj``: its qualified name, else its type and ``name``."""
    qualified = qualified_name(obj)
    if qualified is not None:
        return qualified
    name = getattr(obj, "name", None)
    return f"{type(obj).__name__} {name!r}" if name is not None else repr(obj)


def same_value(a: Any, b: Any) -> bool:
    """Structural equality that compares numpy arrays, dataclasses and containers.

    Classes and functions inside are compared with :func:`same_definition`.
    """
    if a is b:
        return True
    if qualified_name(a) is not None or qualified_name(b) is not None:
        return same_definition(a, b)
    if type(a) is not type(b):
        return False
    np = sys.modules.get("numpy")  # not imported here: an array means numpy is loaded
    if np is not None and isinstance(a, np.ndarray):
        return a.shape == b.shape and bool(np.array_equal(a, b))
    if is_dataclass(a):
        return all(same_value(getattr(a, f.name), getattr(b, f.name)) for f in fields(a))
    if isinstance(a, Mapping):
        return a.keys() == b.keys() and all(same_value(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def same_definition(a: Any, b: Any) -> bool:
    """True when registering ``b`` over ``a`` is not a clash.

    The identical object; or two classes/functions of the same module and
    qualified name (what a module reload creates) unless that name is a
    lambda or a nested definition (``<lambda>``, ``<locals>``: one qualified
    name, possibly different code); or two data objects that are equal
    (:func:`same_value`).
    """
    if a is b:
        return True
    qa, qb = qualified_name(a), qualified_name(b)
    if qa is not None or qb is not None:
        return qa == qb and qa is not None and "<" not in qa
    return same_value(a, b)


def differing_fields(a: Any, b: Any) -> list[str]:
    """Names of the dataclass fields in which ``a`` and ``b`` differ (empty otherwise)."""
    if not (is_dataclass(a) and is_dataclass(b) and type(a) is type(b)):
        return []
    return [f.name for f in fields(a) if not same_value(getattr(a, f.name), getattr(b, f.name))]


class Registry(Generic[T]):
    """Named objects of one kind, with the clash rule and lazy plug-in discovery.

    Parameters
    ----------
    kind : str
        What is registered (``"variant"``, ``"scenario"``, ...), used in messages.
    group : str, optional
        Entry-point group discovered lazily (``"dmpbench.variants"``, ...).
    from_entry_point : callable, optional
        ``from_entry_point(ep_name, obj)`` turns a loaded entry point into the
        objects to register (raising when it is unacceptable).  Default: the
        object itself.
    validate : callable, optional
        ``validate(obj)`` raises ``TypeError``/``ValueError`` for objects
        that cannot be registered.
    name_of : callable
        The name an object registers under (default: its ``name`` attribute).
    definition : callable
        What the clash rule compares (default: the object; the metric
        registry compares the metric functions).
    describe : callable
        How clash messages name an object (default: :func:`describe`).

    Notes
    -----
    Entries keep their registration order (:meth:`values`); :meth:`available`
    lists the names sorted.
    """

    def __init__(
        self,
        kind: str,
        *,
        group: str | None = None,
        from_entry_point: FromEntryPoint | None = None,
        validate: Callable[[T], None] | None = None,
        name_of: Callable[[T], str] = lambda obj: obj.name,  # type: ignore[attr-defined]
        definition: Callable[[T], Any] = lambda obj: obj,
        describe: Callable[[T], str] = describe,
    ) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}
        self._sources: list[Callable[[str | None], None]] = []
        self._validate = validate
        self._name_of = name_of
        self._definition = definition
        self._describe = describe
        self._from_entry_point = from_entry_point or (lambda _name, obj: [obj])
        self.plugins: EntryPointGroup | None = (
            None if group is None else EntryPointGroup(group, self._register_entry_point)
        )

    # ------------------------------------------------------------------ #
    # registration
    # ------------------------------------------------------------------ #
    def register(self, obj: T) -> T:
        """Register ``obj`` under its name and return it (usable as a decorator).

        Raises
        ------
        TypeError, ValueError
            If ``validate`` rejects ``obj``, its name is empty, or another
            definition is registered under the name (the message names both).
        """
        if self._validate is not None:
            self._validate(obj)
        name = self._name_of(obj)
        if not name or not isinstance(name, str):
            raise ValueError(f"a {self.kind} needs a non-empty name, got {name!r}")
        existing = self._items.get(name)
        if existing is not None and not same_definition(
            self._definition(existing), self._definition(obj)
        ):
            differ = differing_fields(self._definition(existing), self._definition(obj))
            why = f" (they differ in: {', '.join(differ)})" if differ else ""
            raise ValueError(
                f"{self.kind} name '{name}' is already registered by "
                f"{self._describe(existing)}; cannot register {self._describe(obj)} "
                f"under it{why}"
            )
        self._items[name] = obj
        return obj

    def unregister(self, name: str) -> None:
        """Remove ``name`` (for tests and plug-in reloading); unknown names are ignored."""
        self._items.pop(name, None)

    def _register_entry_point(self, ep_name: str, obj: Any) -> None:
        for item in self._from_entry_point(ep_name, obj):
            self.register(item)

    def add_source(self, source: Callable[[str | None], None]) -> None:
        """Add a lazy source: ``source(name)`` registers what it can for a lookup of
        ``name`` that missed, or everything for ``source(None)`` (:meth:`available`).
        Sources run before the entry-point group is discovered."""
        self._sources.append(source)

    # ------------------------------------------------------------------ #
    # lookup
    # ------------------------------------------------------------------ #
    def load_plugins(self) -> list[PluginError]:
        """Discover the entry-point group (once); return its failures."""
        return [] if self.plugins is None else self.plugins.load()

    def get(self, name: str) -> T:
        """The object registered as ``name``.

        Raises
        ------
        ValueError
            ``unknown <kind> '<name>'; available: ...`` when nothing has that
            name after the sources and plug-ins were consulted.
        """
        for source in self._sources:
            if name in self._items:
                break
            source(name)
        if name not in self._items:
            self.load_plugins()
        try:
            return self._items[name]
        except KeyError:
            raise ValueError(
                f"unknown {self.kind} '{name}'; available: {', '.join(self.available())}"
            ) from None

    def available(self) -> list[str]:
        """Sorted names, after every source and the plug-ins were consulted."""
        for source in self._sources:
            source(None)
        self.load_plugins()
        return sorted(self._items)

    def __contains__(self, name: object) -> bool:
        """Whether ``name`` is registered now (no sources or plug-ins consulted)."""
        return name in self._items

    def values(self) -> list[T]:
        """The objects registered now, in registration order (no discovery)."""
        return list(self._items.values())

    @property
    def entries(self) -> dict[str, T]:
        """The live name -> object mapping (no discovery; for tests and inspection)."""
        return self._items
