"""The variant registry: ``create(name, **params)`` and ``available()``.

Built-in variants register themselves on import of :mod:`dmpbench.variants`; plug-ins
register through :func:`register` (or the ``dmpbench.variants`` entry points,
discovered lazily on the first lookup).  The registry is a
:class:`dmpbench.registry.Registry`: re-registering the same class (or, after a
module reload, the class of the same module and qualified name) is fine,
another class under a taken name raises ``ValueError`` naming both.
"""

from __future__ import annotations

from typing import Any, TypeVar

from ..registry import Registry
from .interface import CAPABILITIES, Variant

V = TypeVar("V", bound=type[Variant])

#: Entry-point group of variant plug-ins.
VARIANTS_GROUP = "dmpbench.variants"


def _validate(cls: type[Variant]) -> None:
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


def _from_entry_point(ep_name: str, obj: Any) -> list[type[Variant]]:
    """An entry point names a Variant subclass whose ``name`` is the entry-point name."""
    if not (isinstance(obj, type) and issubclass(obj, Variant)):
        raise TypeError(f"entry point must name a Variant subclass, got {obj!r}")
    if obj.name != ep_name:
        raise ValueError(
            f"entry point name '{ep_name}' differs from {obj.__name__}.name '{obj.name}'"
        )
    return [obj]


#: The registered variant classes by name.
VARIANTS: Registry[type[Variant]] = Registry(
    "variant", group=VARIANTS_GROUP, from_entry_point=_from_entry_point, validate=_validate
)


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
    VARIANTS.register(cls)
    return cls


def unregister(name: str) -> None:
    """Remove ``name`` from the registry (for tests and plug-in reloading)."""
    VARIANTS.unregister(name)


def get(name: str) -> type[Variant]:
    """Return the class registered as ``name``.

    Raises
    ------
    ValueError
        If no variant has that name (the message lists the available ones).
    """
    return VARIANTS.get(name)


def create(name: str, **params: Any) -> Variant:
    """Instantiate the variant ``name`` with hyper-parameters ``params``."""
    return get(name)(**params)


def configured(name: str, **params: Any) -> Variant | type[Variant]:
    """The variant ``name`` as configured by ``params``, to read its label, capabilities, stopping.

    An instance, whose :class:`~dmpbench.variants.per_instance` attributes are those it
    runs with (e.g. ``measured_state`` of ``dmp`` with ``phase_stopping > 0``, the
    stopping rule a pose variant takes from its position variant).  The class only when
    the constructor refuses ``params`` (a cell of that configuration fails and says
    why): its declared values, which for every built-in variant are those of an
    instance with the default parameters.

    Raises
    ------
    ValueError
        If no variant has that name.
    """
    cls = get(name)
    try:
        return cls(**params)
    except Exception:  # the cells of this configuration report the error
        return cls


def available() -> list[str]:
    """Sorted names of the registered variants (built-ins and plug-ins)."""
    return VARIANTS.available()


#: Separates a variant from a named second configuration of it: ``mp_dmp@defaults``.
CONFIGURATION_SEPARATOR = "@"


def is_ranked(name: str) -> bool:
    """Whether the variant ``name`` takes part in rankings.

    A name ``base@configuration`` (e.g. ``mp_dmp@defaults``, a peer library's own
    default configuration) is a labelled second configuration of ``base``: it runs
    in the same grid with its own settings (the scenarios do not hand it the grid's
    basis size, docs/method-scenarios.md §5) and appears in the full tables, while
    the verdict rankings, the LASA rankings and the critical-difference diagrams
    leave it out.  Decided from the name alone, so that reports read committed
    results without the variant installed.

    >>> is_ranked("mp_dmp"), is_ranked("mp_dmp@defaults")
    (True, False)
    """
    return CONFIGURATION_SEPARATOR not in str(name)
