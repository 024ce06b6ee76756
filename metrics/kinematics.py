"""Kinematics of the executed positions, and checks of what a variant reports.

docs/method-metrics.md §1.8 (conventions in §0).  Every kinematic metric uses the
derivatives of the *positions* a variant produced, not the ``dy``/``ddy`` it
reports: a variant cannot make its run look smooth by reporting smooth
derivatives.

* :func:`executed_derivatives`: velocity of the positions by central
  differences at the control period (one-sided, second order at the two ends,
  the scheme the metrics apply to the demo), acceleration by the compact second
  difference.
* :func:`state_consistency`: how far the reported ``dy``/``ddy`` are from what
  the positions did in each step, relative to it (RMS over the run), for the
  best-fitting one-step integration rule.
* :func:`position_jumps`: the part of a step at an event that the velocity
  before and after does not explain -- a jump in position.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..variants.interface import FloatArray
from .alignment import as_samples, central_difference, dedupe

#: Relative RMS discrepancy (reported - executed velocity) above which a reported state
#: does not integrate to its positions (docs/method-metrics.md §1.8).
VELOCITY_CONSISTENCY_TOL = 0.05
#: The same for the acceleration (looser: a step of the reported acceleration at an event
#: is spread over a few samples by the differences).
ACCELERATION_CONSISTENCY_TOL = 0.25
#: A jump at an event larger than this times the largest step the run takes elsewhere
#: is a jump in position (docs/method-metrics.md §1.8).
POSITION_JUMP_TOL = 1.0
#: Absolute floor [m/s, m/s²] of the scale in :func:`state_consistency`: a run whose
#: positions move slower than this (a frozen one) is compared with the floor, so that
#: rounding noise of a motionless state is not a relative discrepancy of order 1.
SCALE_FLOOR = 1e-6
#: Samples dropped at each end before comparing reported and executed derivatives
#: (the one-sided differences there lag the run's start and stop).
EDGE = 2


def executed_derivatives(t: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Velocity and acceleration of the positions ``y`` (repeated stamps dropped first).

    ``v = D y`` with ``D`` the central difference of
    :func:`.alignment.central_difference` (second order, one-sided at the ends), and
    ``a`` the compact second difference ``a_k = (w_k − w_{k−1}) / ((Δt_k + Δt_{k−1}) / 2)``
    of the step velocities ``w_k = (y_{k+1} − y_k) / Δt_k`` inside, repeated at the two
    ends.  The compact stencil keeps a step of the acceleration a step (a second central
    difference would spread it over four samples and halve it).

    Parameters
    ----------
    t : array_like, shape (M,)
    y : array_like, shape (M, n) or (M,)

    Returns
    -------
    v, a : numpy.ndarray, shape (M', n)
        On the de-duplicated samples (``M' <= M``).
    """
    t, y = as_samples(t, y, "y")
    t, y = dedupe(t, y)
    v = central_difference(t, y)
    return v, second_difference(t, y)


def second_difference(t: FloatArray, y: FloatArray) -> FloatArray:
    """The compact second difference of :func:`executed_derivatives` (``t`` increasing)."""
    if t.size < 3:
        return np.zeros_like(y)
    h = np.diff(t)[:, None]
    w = np.diff(y, axis=0) / h
    inner = np.diff(w, axis=0) / (0.5 * (h[1:] + h[:-1]))
    return np.concatenate([inner[:1], inner, inner[-1:]])


def relative_rms(reported: ArrayLike, executed: ArrayLike, floor: float = 0.0) -> float:
    """``RMS_k ||reported_k − executed_k|| / max(RMS_k ||executed_k||, floor)``.

    0 when both signals are equal; ``inf`` when the scale is 0 but the signals differ.
    """
    r = np.asarray(reported, dtype=float)
    e = np.asarray(executed, dtype=float)
    if r.shape != e.shape:
        raise ValueError(f"reported {r.shape} and executed {e.shape} signals differ in shape")
    if r.size == 0:
        raise ValueError("relative_rms needs at least one sample")
    diff = float(np.sqrt(np.mean(np.sum((r - e) ** 2, axis=-1))))
    scale = max(float(np.sqrt(np.mean(np.sum(e**2, axis=-1)))), floor)
    if scale > 0:
        return diff / scale
    return 0.0 if diff == 0 else float("inf")


def _best_rule(target: FloatArray, rules: list[FloatArray]) -> float:
    """The smallest :func:`relative_rms` of ``target`` against any of ``rules``."""
    return min(relative_rms(r, target, SCALE_FLOOR) for r in rules)


def state_consistency(
    t: ArrayLike,
    y: ArrayLike,
    dy: ArrayLike,
    ddy: ArrayLike,
    edge: int = EDGE,
    event_times: ArrayLike = (),
    half_width: int = 3,
) -> tuple[float, float]:
    """How far the reported velocity and acceleration are from what the positions did.

    With ``w_k = (y_{k+1} − y_k) / Δt_k`` (the velocity of step ``k``) and
    ``b_k = (w_k − w_{k−1}) / ((Δt_k + Δt_{k−1}) / 2)`` (the positions' second
    difference at sample ``k``)::

        c_v = min_rule RMS_k ||rule_k(ẏ) − w_k|| / RMS_k ||w_k||
        c_a = min_rule RMS_k ||rule_k(ÿ) − b_k|| / RMS_k ||b_k||

    where the rules are the one-step integrators a variant may use: for the
    velocity ``ẏ_k`` (explicit Euler), ``ẏ_{k+1}`` (semi-implicit) and their mean
    (trapezoidal); for the acceleration ``ÿ_{k−1}``, ``ÿ_k``, ``ÿ_{k+1}`` and the two
    means of neighbours.  A variant integrating its own state by any of them scores
    0 up to rounding and higher-order terms (analytic derivatives: ``O(dt²)``); one
    whose reported state does not integrate to its positions does not.  ``edge``
    samples are dropped at each end, and the samples within ``half_width`` median
    steps of each of ``event_times`` (an event may change the reported acceleration
    between the step that integrates it and the state that logs it; what the positions
    do there is judged by :func:`position_jumps`).  Each scale is at least
    :data:`SCALE_FLOOR`.

    Raises
    ------
    ValueError
        For mismatched shapes or fewer than ``2 edge + 3`` distinct samples.
    """
    t, y = as_samples(t, y, "y")
    _, dy = as_samples(t, dy, "dy")
    _, ddy = as_samples(t, ddy, "ddy")
    if not dy.shape == ddy.shape == y.shape:
        raise ValueError(f"y, dy, ddy differ in shape: {y.shape}, {dy.shape}, {ddy.shape}")
    t, y, dy, ddy = dedupe(t, y, dy, ddy)
    m = t.size
    if m < 2 * edge + 3:
        raise ValueError(f"state_consistency needs at least {2 * edge + 3} distinct samples")
    h = np.diff(t)[:, None]
    w = np.diff(y, axis=0) / h  # step k = 0..M-2 (a_k of executed_derivatives is b_k)
    idx = np.arange(max(edge, 1), m - 1 - max(edge, 1))
    near = np.zeros(m, dtype=bool)
    step = float(np.median(h))
    for te in np.atleast_1d(np.asarray(event_times, dtype=float)):
        near |= np.abs(t - te) <= (half_width + 1e-9) * step
    idx = idx[~(near[idx] | near[idx + 1])]
    if idx.size == 0:
        raise ValueError("no sample left to compare outside the event windows")
    ks = idx  # steps compared
    c_v = _best_rule(w[ks], [dy[ks], dy[ks + 1], 0.5 * (dy[ks] + dy[ks + 1])])
    b = np.diff(w, axis=0) / (0.5 * (h[1:] + h[:-1]))  # sample k = 1..M-2 at row k-1
    js = idx  # samples compared
    bk = b[js - 1]
    c_a = _best_rule(
        bk,
        [
            ddy[js - 1],
            ddy[js],
            ddy[js + 1],
            0.5 * (ddy[js - 1] + ddy[js]),
            0.5 * (ddy[js] + ddy[js + 1]),
        ],
    )
    return c_v, c_a


def unexplained_steps(y: FloatArray) -> FloatArray:
    """``e_k = ||Δy_k − (Δy_{k−1} + Δy_{k+1}) / 2||`` for the interior steps ``k = 1..M−3``.

    ``Δy_k = y_{k+1} − y_k``.  For a smooth motion ``e_k`` is of order ``dt³`` (half the
    third difference); a step of the velocity adds ``Δv dt / 2``, one of the position
    ``Δy`` itself: the part of step ``k`` the neighbouring steps do not explain.
    Returned for steps ``1..M−3`` (index ``i`` is step ``i + 1``).
    """
    d = np.diff(np.asarray(y, dtype=float), axis=0)
    if d.shape[0] < 3:
        return np.zeros(0)
    return np.linalg.norm(d[1:-1] - 0.5 * (d[:-2] + d[2:]), axis=1)


def position_jumps(
    t: ArrayLike,
    y: ArrayLike,
    event_times: ArrayLike,
    dt: float,
    half_width: int = 2,
) -> tuple[FloatArray, float]:
    """The largest unexplained step around each event, and the run's largest step elsewhere.

    ``J_e = max_{k : t_k ∈ [t_e − w dt, t_e + w dt]} e_k`` (:func:`unexplained_steps`,
    ``w = half_width``), and ``s_ref = max ||Δy_k||`` over the steps outside every event
    window: the farthest the run moves in one control period without an event.
    ``J_e > s_ref`` means a jump in position at event ``e`` (:data:`POSITION_JUMP_TOL`).

    Returns
    -------
    per_event : numpy.ndarray, shape (E,)
        NaN for an event whose window holds no interior step.
    reference : float
        ``s_ref`` (NaN when every step is inside an event window).
    """
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    if half_width < 0:
        raise ValueError(f"half_width must be >= 0, got {half_width}")
    t, y = as_samples(t, y, "y")
    t, y = dedupe(t, y)
    if t.size < 4:
        raise ValueError("at least 4 distinct samples are needed to find a position jump")
    steps = np.linalg.norm(np.diff(y, axis=0), axis=1)
    tk = t[:-1]
    excess = unexplained_steps(y)
    te = np.atleast_1d(np.asarray(event_times, dtype=float))
    tol = 1e-9 * dt
    outside = np.ones(steps.size, dtype=bool)
    per = np.full(te.shape, np.nan)
    for i, e in enumerate(te):
        win = (tk >= e - half_width * dt - tol) & (tk <= e + half_width * dt + tol)
        outside &= ~win
        inner = win[1:-1]
        if np.any(inner):
            per[i] = float(excess[inner].max())
    reference = float(steps[outside].max()) if np.any(outside) else float("nan")
    return per, reference
