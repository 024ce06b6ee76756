"""Input validation shared by the variants: finite arrays, vectors, positive scalars and gains."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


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
    if arr.dtype.kind == "c":  # a cast to float would only warn, and drop the imaginary part
        raise ValueError(f"{name} must be real, got complex values (dtype {arr.dtype})")
    if arr.dtype != np.float64:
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
        return all(map(math.isfinite, arr.ravel().tolist()))
    return bool(np.isfinite(arr).all())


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


def spring_damper(stiffness: float, damping: float | None) -> tuple[float, float]:
    """Validated gains ``(K, D)`` of a transformation system; default ``D = 2 sqrt(K + 10)``.

    Parameters
    ----------
    stiffness : float
        ``K``, finite and > 0.
    damping : float or None
        ``D``, finite and >= 0; ``None`` gives ``2 sqrt(K + 10)`` (gmp_lib, [M]).

    Returns
    -------
    tuple of float
        ``(K, D)``.

    Raises
    ------
    ValueError
        If ``stiffness`` is not a finite number > 0 or ``damping`` not a finite number >= 0.
    """
    try:
        ok = math.isfinite(stiffness) and stiffness > 0
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"stiffness must be > 0, got {stiffness!r}")
    if damping is None:
        return float(stiffness), float(2.0 * np.sqrt(stiffness + 10.0))
    try:
        ok = math.isfinite(damping) and damping >= 0
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"damping must be finite and >= 0, got {damping!r}")
    return float(stiffness), float(damping)


def euler_step_bound(stiffness: float, damping: float, time_scale: float = 1.0) -> float:
    """The largest explicit-Euler step [s] this module treats as stable for a spring-damper.

    For ``tau^2 y'' = -K y - D tau y'`` (``tau = time_scale``) with eigenvalues
    ``lambda``, explicit Euler is stable for ``h < 2 Re(-lambda) / |lambda|^2``;
    the bound returned is half of that, ``min Re(-lambda) / |lambda|^2``
    (``1/|lambda|`` for real eigenvalues: no overshoot of the mode either).

    Parameters
    ----------
    stiffness, damping : float
        ``K > 0`` and ``D >= 0``.
    time_scale : float
        ``tau > 0``.

    Returns
    -------
    float
        The bound (``inf`` if the system has no damping: explicit Euler then
        grows at any step, and sub-stepping would not help).
    """
    disc = complex(damping * damping - 4.0 * stiffness) ** 0.5
    bound = math.inf
    for lam in ((-damping + disc) / (2.0 * time_scale), (-damping - disc) / (2.0 * time_scale)):
        mag2 = abs(lam) ** 2
        if mag2 > 0 and -lam.real > 1e-9 * abs(lam):  # undamped: sub-steps cannot help
            bound = min(bound, -lam.real / mag2)
    return bound


#: The most equal sub-steps one ``Variant.step`` may take: a variant that sub-steps with
#: ``h`` accepts ``dt <= MAX_SUBSTEPS * h`` (:func:`substep_limit`; docs/plugins.md §2.1).
MAX_SUBSTEPS = 10_000


def substep_limit(bound: float) -> float:
    """The longest step [s] that :data:`MAX_SUBSTEPS` sub-steps of at most ``bound`` cover."""
    return MAX_SUBSTEPS * bound


def euler_substeps(dt: float, bound: float) -> int:
    """Number of equal sub-steps of ``dt`` within ``bound`` each (1 if ``dt <= bound``).

    Raises
    ------
    ValueError
        If that would be more than :data:`MAX_SUBSTEPS` (the count stays a small int).
    """
    if dt <= bound:
        return 1
    if not dt <= substep_limit(bound):
        raise ValueError(f"dt = {dt!r} s needs more than {MAX_SUBSTEPS} sub-steps of {bound!r} s")
    return math.ceil(dt / bound)
