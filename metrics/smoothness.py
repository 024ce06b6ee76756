"""Smoothness: jerk and continuity at events (docs/method-metrics.md §1.5, M11-M13, L5).

Convention: the jerk is the central difference (:func:`.alignment.central_difference`)
of the *logged* acceleration, i.e. one more difference of the quantity the
variant integrates; when the acceleration log is itself a second difference of
positions, this is a third difference of positions.  :func:`third_derivative`
gives the purely position-based value.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..variants.interface import FloatArray
from .alignment import as_samples, central_difference, dedupe


def jerk_profile(t: ArrayLike, ddy: ArrayLike) -> FloatArray:
    """``d³y/dt³`` as the central difference of the accelerations (repeated stamps dropped)."""
    t, ddy = as_samples(t, ddy, "ddy")
    t, ddy = dedupe(t, ddy)
    return central_difference(t, ddy)


def third_derivative(t: ArrayLike, y: ArrayLike) -> FloatArray:
    """``d³y/dt³`` from positions alone: three central differences (repeated stamps dropped)."""
    t, y = as_samples(t, y, "y")
    t, y = dedupe(t, y)
    x = y
    for _ in range(3):
        x = central_difference(t, x)
    return x


def integrated_squared_jerk(t: ArrayLike, jerk: ArrayLike) -> float:
    """``J = ∫ ||d³y/dt³||² dt`` by the trapezoidal rule (M12)."""
    t, jerk = as_samples(t, jerk, "jerk")
    t, jerk = dedupe(t, jerk)
    return float(np.trapezoid((jerk**2).sum(axis=1), t))


def log_dimensionless_jerk(duration: float, peak_speed: float, squared_jerk: float) -> float:
    """LDLJ ``= −ln( (t_end − t_0)^3 / v_peak^2 · ∫ ||d³y/dt³||² dt )`` (M12).

    Higher (less negative) is smoother; ``+inf`` for zero jerk, NaN without motion.
    """
    if not duration > 0:
        raise ValueError(f"duration must be > 0, got {duration!r}")
    if peak_speed <= 0:
        return math.nan
    if squared_jerk <= 0:
        return math.inf
    return -math.log(duration**3 / peak_speed**2 * squared_jerk)


def step_jumps(t: ArrayLike, x: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Per-step change ``||x_{k+1} − x_k||`` and the time ``t_k`` of each step's start."""
    t, x = as_samples(t, x)
    t, x = dedupe(t, x)
    return np.linalg.norm(np.diff(x, axis=0), axis=1), t[:-1]


def jumps_at_events(
    t: ArrayLike,
    x: ArrayLike,
    event_times: ArrayLike,
    dt: float,
    half_width: int = 2,
) -> tuple[FloatArray, float]:
    """Largest step change of ``x`` around each event, and the typical step (M11).

    ``Δx_e = max_{k : t_k ∈ [t_e − w·dt, t_e + w·dt]} ||x_{k+1} − x_k||`` with ``w =
    half_width``; the typical step is ``median_k ||x_{k+1} − x_k||`` over the run.

    Parameters
    ----------
    t : array_like, shape (M,)
    x : array_like, shape (M, n)
        Accelerations for M11 (velocities for M13, then divide by ``dt``).
    event_times : array_like, shape (E,)
    dt : float
        Control period.
    half_width : int
        Window half-width in control periods (2 in docs/method-metrics.md §1.5).

    Returns
    -------
    per_event : numpy.ndarray, shape (E,)
        NaN for an event whose window contains no step.
    typical : float
    """
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    if half_width < 0:
        raise ValueError(f"half_width must be >= 0, got {half_width}")
    jumps, tk = step_jumps(t, x)
    if jumps.size == 0:
        raise ValueError("at least 2 samples are needed for step changes")
    te = np.atleast_1d(np.asarray(event_times, dtype=float))
    tol = 1e-9 * max(dt, 1e-12)
    out = np.full(te.shape, np.nan)
    for i, e in enumerate(te):
        sel = (tk >= e - half_width * dt - tol) & (tk <= e + half_width * dt + tol)
        if np.any(sel):
            out[i] = float(jumps[sel].max())
    return out, float(np.median(jumps))


def jump_ratio(jump: float, typical: float) -> float:
    """``jump / typical``; ``inf`` for a jump over a zero typical step, 1 when both are 0."""
    if typical > 0:
        return jump / typical
    return math.inf if jump > 0 else 1.0
