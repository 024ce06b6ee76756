"""Input validation shared by the variants: finite arrays, vectors, positive scalars, integers."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: numpy's float64 dtype, one object: an array of floats has this very dtype.
FLOAT64: np.dtype[np.float64] = np.dtype(np.float64)


def as_finite_array(value: ArrayLike, name: str, ndim: int | None = None) -> FloatArray:
    """Convert ``value`` to a float array, raising ``ValueError`` naming ``name``.

    Parameters
    ----------
    value : array_like
        The input.
    name : str
        Name used in error messages.
    ndim : int, optional
        Required number of dimensions.

    Returns
    -------
    numpy.ndarray
        A float64 copy of ``value``.

    Raises
    ------
    ValueError
        If ``value`` is not numeric, is complex, has another number of
        dimensions than ``ndim`` or contains NaN or infinite values.
    """
    try:
        arr = np.array(value)  # a copy, of the dtype numpy infers
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric: {exc}") from exc
    if arr.dtype is not FLOAT64:  # (the common case costs one identity test)
        if arr.dtype.kind == "c":  # a cast to float would only warn, and drop the imaginary part
            raise ValueError(f"{name} must be real, got complex values (dtype {arr.dtype})")
        try:
            arr = arr.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be numeric: {exc}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if not _all_finite(arr):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def _all_finite(arr: FloatArray) -> bool:
    """Whether every value of the float array is finite (in plain floats for a few values)."""
    if arr.size <= 16:  # a goal or a state: cheaper than two numpy calls
        return all_finite_vector(arr if arr.ndim == 1 else arr.ravel())
    return bool(np.isfinite(arr).all())


def all_finite_vector(vector: FloatArray) -> bool:
    """Whether every entry of the 1-D float64 array ``vector`` is finite (plain floats).

    The test of :func:`as_finite_array` for a vector of any length: a finite sum of
    the entries has no NaN or infinite term; a sum that overflowed looks at each.
    """
    values = vector.tolist()
    return math.isfinite(sum(values)) or all(map(math.isfinite, values))


def vector_shape(arr: FloatArray, name: str, n: int) -> FloatArray:
    """``arr`` (already a float array) as shape ``(n,)`` (a scalar allowed for ``n == 1``).

    Raises
    ------
    ValueError
        Naming ``name`` and the shape, unless it is ``(n,)``.
    """
    if arr.ndim == 0 and n == 1:
        arr = arr.reshape(1)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got shape {arr.shape}")
    return arr


def as_vector(value: ArrayLike, name: str, n: int) -> FloatArray:
    """Return ``value`` as a finite vector of length ``n`` (scalars allowed for ``n == 1``)."""
    return vector_shape(as_finite_array(value, name), name, n)


def positive_scalar(value: float, name: str) -> float:
    """Return ``value`` as a float, raising ``ValueError`` unless finite and > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(x) or x <= 0.0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return x


def is_integer(value: object) -> bool:
    """Whether ``value`` is an integer: an ``int`` or numpy integer, or an integral float.

    ``bool`` is not (``True`` is no count of kernels), nor a string (``"25"``).
    """
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, (int, np.integer)):
        return True
    return isinstance(value, (float, np.floating)) and math.isfinite(value) and value == int(value)


def integer(value: object, name: str) -> int:
    """Return ``value`` as an int, raising ``TypeError`` naming ``name`` unless :func:`is_integer`.

    Examples
    --------
    >>> integer(25.0, "n_kernels")
    25
    >>> integer(2.5, "n_kernels")
    Traceback (most recent call last):
    ...
    TypeError: n_kernels must be an integer, got 2.5 (float)
    """
    if not is_integer(value):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    return int(value)  # type: ignore[call-overload]  # is_integer: an int or an integral float


def integer_at_least(value: object, name: str, minimum: int) -> int:
    """Return ``value`` as an int, raising unless it is an integer ``>= minimum``.

    Raises
    ------
    TypeError
        If ``value`` is not an integer (:func:`is_integer`).
    ValueError
        If it is below ``minimum``.
    """
    n = integer(value, name)
    if n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return n
