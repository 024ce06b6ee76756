"""Packed layouts: the named rows (or entries) of one array that compiled code indexes.

numba's call costs about 0.1 µs per array argument, so an execution's data travel in a few
packed arrays.  A :class:`Layout` declares the names of one array's rows once; the compiled
module unpacks :attr:`Layout.indices` into its module constants (frozen into the machine
code, checked against the names by tests/test_compiled_sources.py), and the Python side
reads indices by name (``VEC.goal``), makes arrays (:meth:`Layout.zeros`) and packs
vectors by keyword (:meth:`Layout.pack`), so that no index constant leaves its module.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray


class Layout:
    """The named rows of one packed array.

    Parameters
    ----------
    name : str
        The array's name (in error messages).
    fields : sequence of str
        The rows' names, in order (valid identifiers).
    prefix : str
        The prefix of the compiled module's constants (``V_`` for ``V_GOAL``).

    Attributes
    ----------
    fields : tuple of str
        The names.
    indices : tuple of int
        ``0 .. len - 1``, to unpack into the module constants.
    """

    def __init__(self, name: str, fields: Sequence[str], prefix: str) -> None:
        if len(set(fields)) != len(fields) or not all(f.isidentifier() for f in fields):
            raise ValueError(f"layout {name}: fields must be distinct identifiers, got {fields}")
        self.name, self.prefix = name, prefix
        self.fields = tuple(fields)
        self.indices = tuple(range(len(self.fields)))
        self._index = dict(zip(self.fields, self.indices, strict=True))
        for field, i in self._index.items():
            object.__setattr__(self, field, i)

    def __getattr__(self, field: str) -> int:  # only for names that are not fields
        raise AttributeError(f"layout {self.name} has no field {field!r} (fields: {self.fields})")

    def __len__(self) -> int:
        return len(self.fields)

    def constants(self) -> dict[str, int]:
        """``{prefix + FIELD: index}``: the names the compiled module's constants must have."""
        return {self.prefix + f.upper(): i for f, i in self._index.items()}

    def zeros(self, *trailing: int) -> NDArray[np.float64]:
        """A zero array of this layout's rows, each of shape ``trailing``."""
        return np.zeros((len(self), *trailing))

    def pack(self, **values: float) -> NDArray[np.float64]:
        """A vector of every field's value, given by name.

        Raises
        ------
        ValueError
            Naming the fields missing from ``values`` and the names that are not fields.
        """
        missing = [f for f in self.fields if f not in values]
        unknown = sorted(set(values) - set(self.fields))
        if missing or unknown:
            raise ValueError(f"layout {self.name}: missing {missing}, unknown {unknown}")
        return np.array([float(values[f]) for f in self.fields])
