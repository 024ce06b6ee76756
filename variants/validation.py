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
    """
    try:
        arr = np.array(value, dtype=float)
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


def integer_at_least(value: float, name: str, minimum: int) -> int:
    """Return ``value`` as an int, raising ``ValueError`` unless it is an integer ``>= minimum``."""
    if int(value) != value or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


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


def euler_substeps(dt: float, bound: float) -> int:
    """Number of equal sub-steps of ``dt`` within ``bound`` each (1 if ``dt <= bound``)."""
    if dt <= bound:
        return 1
    return math.ceil(dt / bound)
