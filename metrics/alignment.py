"""Sample hygiene and time alignment shared by every metric (docs/method-metrics.md §0).

* :func:`dedupe` drops repeated time stamps (``demo_data3`` and MPC logs repeat
  every sample), keeping the first (default) or last sample of each stamp.
* :func:`central_difference` is the one finite-difference scheme the metrics
  use when they differentiate: second-order central differences inside,
  second-order one-sided differences at the two ends (``numpy.gradient``; valid
  for non-uniform steps).
* :func:`resample_normalized` evaluates a signal on the normalized-time grid
  ``u_q = q / (Q - 1)``, ``q = 0..Q-1`` (§0), with the derivative rescaling of
  §0: a quantity of derivative order ``k`` is multiplied by ``T**k``, i.e.
  ``T^k x(t_0 + u T)`` is ``d^k y / du^k``.  Samples after ``t_0 + T`` (the
  convergence tail) do not enter.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..variants.interface import FloatArray, as_finite_array, finite_differences

#: Default size of the normalized-time grid (docs/method-metrics.md §0 suggests Q = 500).
DEFAULT_GRID = 500


def as_samples(t: ArrayLike, x: ArrayLike, name: str = "x") -> tuple[FloatArray, FloatArray]:
    """Validate a sampled signal: ``t`` (M,) finite and ``x`` (M, n) (1-D means one DoF).

    Raises
    ------
    ValueError
        If the arrays are non-finite, ``x`` is not (M,) or (M, n), or lengths differ.
    """
    t = as_finite_array(t, "t", ndim=1)
    x = as_finite_array(x, name)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise ValueError(f"{name} must have shape (M, n), got {x.shape}")
    if x.shape[0] != t.shape[0]:
        raise ValueError(f"{name} has {x.shape[0]} samples but t has {t.shape[0]}")
    if t.shape[0] == 0:
        raise ValueError("a signal needs at least one sample")
    return t, x


def duplicate_mask(t: ArrayLike, keep: str = "first", rtol: float = 1e-12) -> np.ndarray:
    """Boolean mask of the samples kept after removing repeated time stamps.

    Parameters
    ----------
    t : array_like, shape (M,)
        Non-decreasing sample times.
    keep : {"first", "last"}
        Which sample of a repeated stamp survives.
    rtol : float
        Stamps closer than ``rtol * max(1, |t|_max)`` count as repeated.

    Raises
    ------
    ValueError
        If ``t`` decreases somewhere or ``keep`` is unknown.
    """
    t = as_finite_array(t, "t", ndim=1)
    if keep not in ("first", "last"):
        raise ValueError(f"keep must be 'first' or 'last', got {keep!r}")
    if t.size < 2:
        return np.ones(t.size, dtype=bool)
    tol = rtol * max(1.0, float(np.max(np.abs(t))))
    d = np.diff(t)
    if np.any(d < -tol):
        k = int(np.argmax(d < -tol))
        raise ValueError(f"time stamps must be non-decreasing (t[{k}]={t[k]!r} > t[{k + 1}])")
    new = d > tol
    if keep == "first":
        return np.concatenate([[True], new])
    return np.concatenate([new, [True]])


def dedupe(t: ArrayLike, *signals: ArrayLike, keep: str = "first") -> tuple[FloatArray, ...]:
    """Remove repeated time stamps from ``t`` and the matching rows of ``signals``.

    Returns
    -------
    tuple of numpy.ndarray
        ``(t, *signals)`` restricted to strictly increasing time stamps.
    """
    t = as_finite_array(t, "t", ndim=1)
    mask = duplicate_mask(t, keep=keep)
    out: list[FloatArray] = [t[mask]]
    for i, x in enumerate(signals):
        arr = np.asarray(x, dtype=float)
        if arr.shape[0] != t.shape[0]:
            raise ValueError(f"signal {i} has {arr.shape[0]} samples but t has {t.shape[0]}")
        out.append(arr[mask])
    return tuple(out)


def central_difference(t: ArrayLike, x: ArrayLike) -> FloatArray:
    """``dx/dt`` by central differences (one-sided at the ends), after de-duplication check.

    Parameters
    ----------
    t : array_like, shape (M,)
        Strictly increasing times (call :func:`dedupe` first).
    x : array_like, shape (M, n) or (M,)

    Returns
    -------
    numpy.ndarray, shape (M, n)
    """
    t, x = as_samples(t, x)
    if t.size < 2:
        raise ValueError("differentiation needs at least 2 samples")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing; call dedupe() first")
    return finite_differences(t, x, "central")


def normalized_grid(n_points: int = DEFAULT_GRID) -> FloatArray:
    """The grid ``u_q = q / (Q - 1)``, ``q = 0..Q-1`` (docs/method-metrics.md §0)."""
    if int(n_points) != n_points or n_points < 2:
        raise ValueError(f"the normalized grid needs an integer Q >= 2, got {n_points!r}")
    return np.linspace(0.0, 1.0, int(n_points))


def covers(t: FloatArray, duration: float, t0: float | None = None) -> bool:
    """True when samples ``t`` reach ``t0 + duration`` (within half a median step)."""
    t0 = float(t[0]) if t0 is None else float(t0)
    step = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    return float(t[-1]) >= t0 + duration - 0.5 * step - 1e-9 * duration


def resample_normalized(
    t: ArrayLike,
    x: ArrayLike,
    duration: float,
    n_points: int = DEFAULT_GRID,
    order: int = 0,
    t0: float | None = None,
) -> FloatArray:
    """``T^order · x(t_0 + u_q T)`` on the normalized grid, by linear interpolation (§0).

    Parameters
    ----------
    t : array_like, shape (M,)
        Sample times; repeated stamps are removed (first kept).
    x : array_like, shape (M, n) or (M,)
        The signal (a position for ``order=0``, a velocity for ``order=1``, ...).
    duration : float
        ``T``: ``T_f`` for executions, ``T_d`` for the demo.
    n_points : int
        ``Q``.
    order : int
        Derivative order of ``x``; the result is multiplied by ``T**order`` so it
        is the ``order``-th derivative with respect to ``u``.
    t0 : float, optional
        Time of ``u = 0`` (default: the first sample).

    Returns
    -------
    numpy.ndarray, shape (Q, n)

    Raises
    ------
    ValueError
        If the samples end before ``t_0 + T`` (more than half a step early).
    """
    return resample_normalized_many(t, [(x, order)], duration, n_points, t0)[0]


def resample_normalized_many(
    t: ArrayLike,
    signals: Sequence[tuple[ArrayLike, int]],
    duration: float,
    n_points: int = DEFAULT_GRID,
    t0: float | None = None,
) -> list[FloatArray]:
    """:func:`resample_normalized` of several signals sampled at the same times ``t``.

    The times are validated, de-duplicated and checked against ``duration`` once;
    each signal ``(x, order)`` gives exactly what ``resample_normalized(t, x,
    duration, n_points, order, t0)`` gives.

    Returns
    -------
    list of numpy.ndarray, shape (Q, n) each
        In the order of ``signals``.

    Raises
    ------
    ValueError
        As :func:`resample_normalized`.
    """
    xs = [(as_samples(t, x)[1], order) for x, order in signals]
    times = as_finite_array(t, "t", ndim=1)
    mask = duplicate_mask(times)
    tu = times[mask]
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be finite and > 0, got {duration!r}")
    if any(order < 0 for _, order in xs):
        raise ValueError(f"order must be >= 0, got {min(order for _, order in xs)}")
    t0 = float(tu[0]) if t0 is None else float(t0)
    if not covers(tu, duration, t0):
        raise ValueError(
            f"samples end at t={tu[-1]:.6g} s, before t0 + T = {t0 + duration:.6g} s; "
            "cannot time-normalize"
        )
    tq = t0 + normalized_grid(n_points) * duration
    out = []
    for x, order in xs:
        x = x[mask]
        values = np.empty((tq.size, x.shape[1]))
        for i in range(x.shape[1]):
            values[:, i] = np.interp(tq, tu, x[:, i])
        out.append(values * duration**order)
    return out
