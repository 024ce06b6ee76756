"""A variant's hyper-parameters read from its constructor signature.

:func:`constructor_params` is :meth:`dmpbench.variants.interface.Variant.get_params`,
:func:`default_basis_size` the default behind ``Variant.basis_size``, and
:func:`check_integer_parameters` the check ``Variant.__new__`` makes of every
constructor parameter annotated ``int`` (docs/plugins.md §2.1 and §2.3).
"""

from __future__ import annotations

import inspect
from functools import cache
from typing import Any, Final

from .basis import basis_path, basis_value
from .core.inputs import integer


def constructor_parameters(cls: type) -> list[inspect.Parameter]:
    """The parameters of ``cls.__init__`` after ``self``."""
    init = cls.__init__  # type: ignore[misc]  # read, never called
    if init is object.__init__:
        return []
    return list(inspect.signature(init).parameters.values())[1:]


def constructor_params(obj: object) -> dict[str, Any]:
    """``obj``'s constructor parameters, each read from the attribute of the same name.

    A ``**kwargs`` parameter is read from the mapping stored under its name and merged
    in, so that ``type(obj)(**constructor_params(obj))`` rebuilds ``obj``.

    Raises
    ------
    TypeError
        If the constructor takes ``*args`` or a parameter is not stored as an attribute
        of the same name (the message names the class and the parameter).
    """
    cls = type(obj)
    out: dict[str, Any] = {}
    for p in constructor_parameters(cls):
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            raise TypeError(f"{cls.__name__}.__init__ takes *{p.name}: use keyword parameters")
        try:
            value = getattr(obj, p.name)
        except AttributeError:
            raise TypeError(
                f"{cls.__name__}.get_params(): constructor parameter '{p.name}' is not "
                f"stored as the attribute self.{p.name} (set it in __init__)"
            ) from None
        if p.kind is inspect.Parameter.VAR_KEYWORD:
            out.update(value)
        else:
            out[p.name] = value
    return out


def default_basis_size(cls: type, name: str, params: dict[str, Any]) -> int | None:
    """The basis size set by the keyword ``name`` in ``params``, else by its default.

    ``name`` is a variant's ``basis_parameter`` (``"n_kernels"``, or ``"keyword.key"``
    for a key of a mapping keyword; :mod:`dmpbench.variants.basis`).
    """
    value = basis_value(params, name)
    if value is None:
        first = basis_path(name)[0]
        defaults = {
            p.name: p.default
            for p in constructor_parameters(cls)
            if p.default is not inspect.Parameter.empty
        }
        value = basis_value({first: defaults.get(first)}, name)
    return value


#: Annotations of an integer parameter (``from __future__ import annotations`` makes them
#: strings), with whether ``None`` is allowed.
_INTEGER_ANNOTATIONS: Final = {
    int: False,
    "int": False,
    "int | None": True,
    "None | int": True,
    "Optional[int]": True,
}


@cache
def _integer_parameters(cls: type) -> tuple[inspect.Signature, dict[str, bool]]:
    """``cls.__init__``'s signature and its ``int`` parameters (name -> None allowed)."""
    sig = inspect.signature(cls.__init__)  # type: ignore[misc]  # read, never called
    ints = {}
    for p in list(sig.parameters.values())[1:]:
        try:
            allow_none = _INTEGER_ANNOTATIONS.get(p.annotation)
        except TypeError:  # an unhashable annotation object: not one of ours
            allow_none = None
        if allow_none is not None:
            ints[p.name] = allow_none
    return sig, ints


def check_integer_parameters(cls: type, args: tuple[Any, ...], kwargs: dict[str, Any]) -> None:
    """Raise ``TypeError`` naming the parameter if an ``int`` one is given a non-integer.

    A wrong call (an unknown keyword, too many arguments) is left to ``__init__``, which
    raises its own ``TypeError``.
    """
    sig, ints = _integer_parameters(cls)
    if not ints:
        return
    try:
        bound = sig.bind_partial(None, *args, **kwargs).arguments
    except TypeError:
        return
    for name, allow_none in ints.items():
        if name in bound and not (allow_none and bound[name] is None):
            integer(bound[name], f"{cls.__name__}: parameter '{name}'")
