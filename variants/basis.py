"""The basis size of a variant: which constructor keyword sets it, and its value.

A variant with a basis (kernels, weights or basis functions per DoF) declares
the constructor keyword that sets their number as its class attribute
:attr:`~dmpbench.variants.interface.Variant.basis_parameter`, e.g.
``"n_kernels"``, movement_primitives' ``"n_weights_per_dim"`` or pydmps'
``"n_bfs"``; a dotted name such as ``"reference_params.n_kernels"`` names a key
of a mapping keyword (the kinematic-limits variants' reference generator).
A variant without a basis declares ``None``.  The scenarios hand the grid's
basis size through :func:`with_basis` (docs/method-scenarios.md §5) and
:attr:`~dmpbench.variants.interface.Variant.basis_size` reads it back
(docs/plugins.md §2.3).

>>> with_basis({"limits": None}, "reference_params.n_kernels", 25)
{'limits': None, 'reference_params': {'n_kernels': 25}}
>>> with_basis({"n_bfs": 12}, "n_bfs", 25)  # a scenario's own setting wins
{'n_bfs': 12}
>>> basis_value({"reference_params": {"n_kernels": 25}}, "reference_params.n_kernels")
25
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def basis_path(parameter: str) -> tuple[str, ...]:
    """The keys of a (dotted) basis parameter name.

    Raises
    ------
    ValueError
        If ``parameter`` is not a dot-separated sequence of Python identifiers.
    """
    keys = tuple(str(parameter).split("."))
    if not isinstance(parameter, str) or not all(k.isidentifier() for k in keys):
        raise ValueError(
            f"basis_parameter must name a constructor keyword (optionally 'keyword.key'), "
            f"got {parameter!r}"
        )
    return keys


def with_basis(
    params: Mapping[str, Any], parameter: str | None, n: int, replace: bool = False
) -> dict[str, Any]:
    """``params`` with the basis size ``n`` set at ``parameter`` (unless already set there).

    Parameters
    ----------
    params : mapping
        Constructor keywords (not modified); a value already given at
        ``parameter`` is kept.
    parameter : str or None
        The variant's :attr:`~dmpbench.variants.interface.Variant.basis_parameter`;
        None (no basis) returns a copy of ``params``.
    n : int
        Basis functions per DoF.
    replace : bool
        Set ``n`` even where ``params`` give a value (default: keep theirs).

    Raises
    ------
    ValueError
        If ``parameter`` is malformed, or a dotted name's mapping keyword holds
        something other than a mapping or None.
    """
    out = dict(params)
    if parameter is None:
        return out
    *outer, last = basis_path(parameter)
    node = out
    for key in outer:
        inner = node.get(key)
        if inner is not None and not isinstance(inner, Mapping):
            raise ValueError(f"basis parameter '{parameter}': '{key}' is {inner!r}, not a mapping")
        node[key] = dict(inner or {})
        node = node[key]
    if replace or node.get(last) is None:
        node[last] = int(n)
    return out


def basis_value(params: Mapping[str, Any], parameter: str) -> int | None:
    """The value at ``parameter`` in ``params``; None where it is not given."""
    node: Any = params
    for key in basis_path(parameter):
        if not isinstance(node, Mapping) or node.get(key) is None:
            return None
        node = node[key]
    return int(node)


__all__ = ["basis_path", "basis_value", "with_basis"]
