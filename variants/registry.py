"""The variant registry: ``create(name, **params)`` and ``available()``.

Built-in variants register themselves on import of :mod:`dmpbench.variants`; plug-ins
register through :func:`register` (or the ``dmpbench.variants`` entry points).
"""

from __future__ import annotations

from typing import Any, TypeVar

from .base import CAPABILITIES, Variant

V = TypeVar("V", bound=type[Variant])

_REGISTRY: dict[str, type[Variant]] = {}


def _load_plugins() -> None:
    """Discover the ``dmpbench.variants`` entry points once (lazily, on first lookup)."""
    from .plugins import load_variant_plugins

    load_variant_plugins()


def register(cls: V) -> V:
    """Register a :class:`Variant` subclass under ``cls.name`` (usable as a decorator).

    Raises
    ------
    TypeError
        If ``cls`` is not a Variant subclass.
    ValueError
        If the name is empty, already taken by another class, or the
        capabilities contain unknown entries.
    """
    if not (isinstance(cls, type) and issubclass(cls, Variant)):
        raise TypeError(f"register() expects a Variant subclass, got {cls!r}")
    name = cls.name
    if not name or not isinstance(name, str):
        raise ValueError(f"{cls.__name__} must set a non-empty class attribute 'name'")
    unknown = set(cls.capabilities) - CAPABILITIES
    if unknown:
        raise ValueError(
            f"variant '{name}' declares unknown capabilities {sorted(unknown)}; "
            f"allowed: {sorted(CAPABILITIES)}"
        )
    existing = _REGISTRY.get(name)
    if existing is not None and existing is not cls:
        if (existing.__module__, existing.__qualname__) != (cls.__module__, cls.__qualname__):
            raise ValueError(f"variant name '{name}' is already registered by {existing!r}")
    _REGISTRY[name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove ``name`` from the registry (for tests and plug-in reloading)."""
    _REGISTRY.pop(name, None)


def get(name: str) -> type[Variant]:
    """Return the class registered as ``name``.

    Raises
    ------
    ValueError
        If no variant has that name (the message lists the available ones).
    """
    if name not in _REGISTRY:
        _load_plugins()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown variant '{name}'; available: {', '.join(available())}") from None


def create(name: str, **params: Any) -> Variant:
    """Instantiate the variant ``name`` with hyper-parameters ``params``."""
    return get(name)(**params)


def available() -> list[str]:
    """Sorted names of the registered variants (built-ins and plug-ins)."""
    _load_plugins()
    return sorted(_REGISTRY)
