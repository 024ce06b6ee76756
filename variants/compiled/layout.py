"""Packed layouts: the named rows (or entries) of one array that compiled code indexes.

numba's call costs about 0.1 µs per array argument, so an execution's data travel in a few
packed arrays.  A :class:`Layout` declares the names of one array's rows once; the compiled
module unpacks :attr:`Layout.indices` into its module constants (frozen into the machine
code, checked against the names by tests/test_compiled_sources.py), and the Python side
reads indices by name (``VEC.goal``), makes arrays (:meth:`Layout.zeros`) and packs
vectors by keyword (:meth:`Layout.pack`), so that no index constant leaves its module.
A compiled step that takes several layouts packed into one vector takes their 2-D parts
out of it with :func:`rows_view`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numba.core import types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic, overload
from numba.np.arrayobj import make_array, populate_array
from numpy.typing import NDArray


class Layout:
    """The named rows of one packed array.

    Parameters
    ----------
    name : str
        The array's name (in error messages).
    fields : sequence of str or (str, int)
        The rows' names, in order (valid identifiers); ``(name, k)`` is a field of ``k``
        rows (its index is the first).  A variable-length tail (kernel centres, weights)
        follows the last field.
    prefix : str
        The prefix of the compiled module's constants (``V_`` for ``V_GOAL``).

    Attributes
    ----------
    fields : tuple of str
        The names.
    indices : tuple of int
        The first row of each field, to unpack into the module constants.
    size : int
        The number of rows of the fields (``len(layout)``).
    """

    def __init__(self, name: str, fields: Sequence[str | tuple[str, int]], prefix: str) -> None:
        named = [(f, 1) if isinstance(f, str) else f for f in fields]
        names = [f for f, _ in named]
        if len(set(names)) != len(names) or not all(f.isidentifier() for f in names):
            raise ValueError(f"layout {name}: fields must be distinct identifiers, got {names}")
        if any(size < 1 for _, size in named):
            raise ValueError(f"layout {name}: every field needs at least one row, got {fields}")
        self.name, self.prefix = name, prefix
        self.fields = tuple(names)
        starts = [0]
        for _, size in named:
            starts.append(starts[-1] + size)
        self.indices = tuple(starts[:-1])
        self.size = starts[-1]
        self._index = dict(zip(self.fields, self.indices, strict=True))
        for field, i in self._index.items():
            object.__setattr__(self, field, i)

    def __getattr__(self, field: str) -> int:  # only for names that are not fields
        raise AttributeError(f"layout {self.name} has no field {field!r} (fields: {self.fields})")

    def __len__(self) -> int:
        return self.size

    def constants(self) -> dict[str, int]:
        """``{prefix + FIELD: index}``: the names the compiled module's constants must have."""
        return {self.prefix + f.upper(): i for f, i in self._index.items()}

    def zeros(self, *trailing: int) -> NDArray[np.float64]:
        """A zero array of this layout's rows, each of shape ``trailing``."""
        return np.zeros((len(self), *trailing))

    def pack(self, **values: float) -> NDArray[np.float64]:
        """A vector of every field's value, given by name (fields of one row only).

        Raises
        ------
        ValueError
            Naming the fields missing from ``values`` and the names that are not fields.
        """
        missing = [f for f in self.fields if f not in values]
        unknown = sorted(set(values) - set(self.fields))
        if missing or unknown:
            raise ValueError(f"layout {self.name}: missing {missing}, unknown {unknown}")
        if self.size != len(self.fields):
            raise ValueError(f"layout {self.name} has fields of several rows: fill it by index")
        return np.array([float(values[f]) for f in self.fields])


def rows_view(buffer: NDArray[np.float64], start: int, rows: int, cols: int) -> NDArray[np.float64]:
    """The C-contiguous ``(rows, cols)`` view of ``buffer[start : start + rows * cols]``.

    An execution's arrays travel to its compiled step as one packed vector (one argument);
    the step takes its 2-D parts out of it with this view.  In compiled code it is built
    directly (:func:`_rows_view`), without the helper numba's ``reshape`` calls (about 150
    instructions, docs/performance.md §4); nothing checks the bounds there, so the caller
    passes a range within ``buffer`` (a 1-D C-contiguous float64 array).
    """
    return buffer[start : start + rows * cols].reshape(rows, cols)


@intrinsic
def _rows_view(
    typingctx: Any, buffer: Any, start: Any, rows: Any, cols: Any
) -> tuple[Any, Any]:  # pragma: no cover - compiled
    """:func:`rows_view` in compiled code: an array struct on ``buffer``'s data and owner."""
    result = types.Array(types.float64, 2, "C")

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        source = make_array(sig.args[0])(context, builder, args[0])
        view = make_array(result)(context, builder)
        intp = context.get_value_type(types.intp)
        offset, n_rows, n_cols = (builder.sext(a, intp) for a in args[1:])
        itemsize = context.get_constant(types.intp, 8)
        populate_array(
            view,
            data=builder.gep(source.data, [offset]),
            shape=[n_rows, n_cols],
            strides=[builder.mul(n_cols, itemsize), itemsize],
            itemsize=itemsize,
            meminfo=source.meminfo,
            parent=source.parent,
        )
        return impl_ret_borrowed(context, builder, result, view._getvalue())

    return result(buffer, start, rows, cols), codegen


@overload(rows_view)
def _rows_view_overload(buffer: Any, start: Any, rows: Any, cols: Any) -> Any:
    if not (
        isinstance(buffer, types.Array)
        and buffer.ndim == 1
        and buffer.layout == "C"
        and buffer.dtype == types.float64
    ):
        return None

    def impl(buffer: Any, start: Any, rows: Any, cols: Any) -> Any:
        return _rows_view(buffer, start, rows, cols)  # type: ignore[call-arg]

    return impl
