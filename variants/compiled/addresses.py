"""Arrays passed to compiled code as the integer addresses of their data.

numba's wrapper converts an integer argument for about 340 instructions less than an
array (docs/performance.md §4), which matters in a call made once per control step.
The caller holds the array whose address it passes, for as long as the address is used
(:class:`~dmpbench.variants.state_pool.AddressedPooledStep` holds each address with its
array); the compiled code views the memory without owning it.

* :func:`address`: a packed vector's address, checked (Python);
* :func:`rows_address`: a state's ``(3, n)`` rows' address (compiled: it is taken once
  per state the regular step makes);
* :func:`address_view`: the float64 vector at an address, in compiled code a
  ``numba.carray`` on the memory, in interpreted code (``NUMBA_DISABLE_JIT=1``) a
  ``ctypes`` view of it.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np
from numba import carray
from numba.core import types
from numba.extending import intrinsic, overload

from ..interface import FloatArray
from .entry_points import ARRAY2, signature
from .jit import jit

__all__ = ["address", "address_view", "data_address", "rows_address"]


def address(e: FloatArray) -> int:
    """The address of the packed vector ``e``'s data.

    Valid as long as ``e`` lives: its owner holds ``e`` with the address, and takes the
    address again for a new vector (a re-pack, a copy, unpickling).

    Raises
    ------
    ValueError
        If ``e`` is not a writeable C-contiguous float64 vector (compiled code writes it).
    """
    if e.dtype != np.float64 or not e.flags.c_contiguous or e.ndim != 1:
        raise ValueError("the packed vector must be a C-contiguous float64 vector")
    if not e.flags.writeable:
        raise ValueError("the packed vector must be writeable (the compiled step writes it)")
    return int(e.ctypes.data)


def address_view(at: int, size: int) -> FloatArray:
    """The float64 vector of ``size`` entries at the address ``at`` (see :func:`address`).

    In compiled code a ``numba.carray`` on the memory: no reference is taken, the caller
    keeps the vector alive.
    """
    return np.ctypeslib.as_array((ctypes.c_double * size).from_address(at))


def data_address(array: FloatArray) -> int:
    """The address of ``array``'s data (``array.ctypes.data``; compiled: :func:`_data_address`)."""
    return int(array.ctypes.data)


@intrinsic
def _float64_pointer(typingctx: Any, at: Any) -> tuple[Any, Any]:  # pragma: no cover - compiled
    """The integer ``at`` as a ``float64*`` (for ``numba.carray``)."""
    result = types.CPointer(types.float64)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        value = context.cast(builder, args[0], sig.args[0], types.intp)
        return builder.inttoptr(value, context.get_value_type(result))

    return result(at), codegen


@intrinsic
def _data_address(typingctx: Any, array: Any) -> tuple[Any, Any]:  # pragma: no cover - compiled
    """:func:`data_address` in compiled code: the array's data pointer as an integer."""

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        data = context.make_array(sig.args[0])(context, builder, args[0]).data
        return builder.ptrtoint(data, context.get_value_type(types.intp))

    return types.intp(array), codegen


@overload(address_view)
def _address_view_overload(at: Any, size: Any) -> Any:
    if not (isinstance(at, types.Integer) and isinstance(size, types.Integer)):
        return None

    def impl(at: Any, size: Any) -> Any:
        return carray(_float64_pointer(at), size)  # type: ignore[call-arg]

    return impl


@overload(data_address)
def _data_address_overload(array: Any) -> Any:
    if not isinstance(array, types.Array):
        return None

    def impl(array: Any) -> Any:
        return _data_address(array)  # type: ignore[call-arg]

    return impl


@jit(signatures=(signature(ARRAY2),))
def rows_address(rows: FloatArray) -> int:
    """The address of the data of the (3, n) rows of a state.

    Compiled, a call costs about a third of ``rows.ctypes.data`` (the pool of the
    regular step calls it once per state it makes).
    """
    return data_address(rows)
