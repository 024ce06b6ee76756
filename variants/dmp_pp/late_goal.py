"""DMP++ goal moves the paper's update cannot follow: a re-timed remainder (docs/method.md §5.13).

The paper's goal update (§5.9) replaces the value of the final-position
constraint.  Late in the motion the current-state constraints accumulated near
``s = 1`` pin the reference there: the replacement then moves the reference's
end only by the fraction ``f = phi(1)^T P phi(1) / eps_f`` of the requested
change, and what it does move it moves through a short stretch of phase,
with a large jump of the commanded acceleration.  After the end (``s = 1``) ``f``
tends to 0 and the goal is no longer followed at all.

The ``"retime"`` policy of :class:`~dmpbench.variants.dmp_pp.primitive.DMPPlusPlus`
predicts both effects before applying the update (:func:`paper_update_effect`)
and, when the update would leave the goal moves undelivered or jolt the acceleration,
re-times the rest of the motion instead: the part of the prior reference
(the demonstration's, not the adapted one) not yet executed, ``s in [s_now, 1]``,
becomes the prior reference of a new
execution over the whole phase ``[0, 1]`` (:func:`remainder_weights`), which
starts from the current state and ends at the new goal, with a duration long
enough to keep its peak acceleration within the demonstrated one
(:func:`retime_duration`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..compiled.late_goal import peak_rows
from ..core.inputs import FloatArray
from ..core.kernels import GaussianBasis, least_squares_weights
from ..core.rls import rls_update

#: One batch of constraints ``(H (N, m), Z (m, n), r (m,))`` for :func:`~.rls.rls_update`.
Batch = tuple[FloatArray, FloatArray, FloatArray]

#: The two late-goal policies of DMP++: re-time the remainder, or the paper's update only.
LATE_GOAL_POLICIES = ("retime", "paper")


def remainder_weights(
    basis: GaussianBasis, W: FloatArray, s_from: float, grid: FloatArray
) -> FloatArray:
    """Weights whose reference on ``[0, 1]`` is the current one on ``[s_from, 1]``, stretched.

    ``W_r = argmin sum_j || W_r^T phi(sigma_j) - W^T phi(s_from + sigma_j (1 - s_from)) ||^2``
    on the phases ``grid`` (least squares, as the training of docs/method.md §1).  For
    ``s_from = 1`` the remainder is the constant end point.

    Parameters
    ----------
    basis : GaussianBasis
        The kernels.
    W : numpy.ndarray, shape (N, n)
        Current weights.
    s_from : float
        Phase the remainder starts at, in [0, 1].
    grid : numpy.ndarray, shape (M,)
        Phases ``sigma_j`` in [0, 1] of the fit.

    Returns
    -------
    numpy.ndarray, shape (N, n)
        ``W_r``.
    """
    targets = basis.values(s_from + grid * (1.0 - s_from)) @ W
    return least_squares_weights(basis.values(grid), targets)


def peak_acceleration(ddphi_grid: FloatArray, W: FloatArray, KsT: FloatArray | None) -> float:
    """``max_j || K_s W^T phi''(s_j) ||``: the reference's peak acceleration per unit phase speed².

    Multiplied by ``sdot^2 = 1/T^2`` it is the peak acceleration of a reference
    run at constant phase speed over ``T`` seconds.
    """
    A = np.ascontiguousarray(ddphi_grid @ W)
    n = A.shape[1]
    return float(peak_rows(A, np.eye(n) if KsT is None else np.ascontiguousarray(KsT), KsT is None))


def retime_duration(
    peak_at: Callable[[float], float],
    t_left: float,
    t_max: float,
    a_max: float,
    t_min: float = 0.0,
    iterations: int = 6,
) -> float:
    """The shortest duration (from ``t_left`` up to ``t_max``) whose plan keeps ``a_max``.

    ``peak_at(T)`` is the plan's peak phase acceleration (:func:`peak_acceleration`)
    for a remainder of ``T`` seconds, so ``peak_at(T) / T^2`` is its peak
    acceleration in time.  Starting from ``t_left`` (the nominal time left, or a
    tenth of ``t_max`` after the end), ``T`` is scaled by ``sqrt(peak / a_max)``
    until the plan keeps the bound (the phase-domain plan depends on ``T`` only
    through the initial velocity and acceleration, so this converges in a few
    rounds; it stops after ``iterations`` and never exceeds ``t_max``).

    Parameters
    ----------
    peak_at : callable
        ``T -> peak phase acceleration`` of the plan made for ``T``.
    t_left : float
        Nominal time left of the current motion (0 after its end).
    t_max : float
        Longest duration accepted (the whole motion's).
    a_max : float
        Acceleration bound (the reference's own peak at start).
    t_min : float
        Shortest duration the canonical system accepts
        (:meth:`~dmpbench.variants.core.canonical.CanonicalSystem.shortest_duration`).
    iterations : int
        Most rounds of the scaling.

    Returns
    -------
    float
        The remainder's duration in seconds.
    """
    T = min(max(t_left, 0.1 * t_max, t_min), max(t_max, t_min))
    for _ in range(iterations):
        ratio = peak_at(T) / (T * T * a_max)
        if ratio <= 1.0 + 1e-9 or T >= t_max:
            break
        T = min(T * math.sqrt(ratio) * 1.02, t_max)  # 2 % margin: the plan shifts with T
    return T


def plan_remainder(
    basis: GaussianBasis,
    W: FloatArray,
    P0: FloatArray,
    s_now: float,
    grid: FloatArray,
    endpoints: Callable[[float], Batch],
    via: list[Batch],
    ddphi_grid: FloatArray,
    KsT: FloatArray | None,
    timing: tuple[float, float, float, float],
    via_limit: float = math.inf,
) -> tuple[FloatArray, FloatArray, FloatArray, float, bool]:
    """The re-timed remainder of a DMP++ motion (docs/method.md §5.13).

    Parameters
    ----------
    basis, W, P0 : GaussianBasis, numpy.ndarray, numpy.ndarray
        Kernels, the prior weights of the current execution (``W_0``, or the
        previous remainder's ``W_r``: not the adapted weights, whose past goals and
        via-points must not outlive their removal) and the prior ``P_0``.
    s_now : float
        Current phase (clamped to [0, 1]).
    grid : numpy.ndarray
        Phases of the remainder's fit (:func:`remainder_weights`).
    endpoints : callable
        ``sdot -> batch`` of the init constraints (current state at 0, goal at 1)
        for a phase speed ``sdot``.
    via : list of batches
        The via-point constraints not yet passed, at their mapped phases.
    ddphi_grid : numpy.ndarray, shape (M, N)
        ``phi''`` on the prior grid (for the plan's peak acceleration).
    KsT : numpy.ndarray or None
        ``K_s^T`` (None for ``K_s = I``).
    timing : tuple of float
        ``(t_left, t_max, a_ref, t_min)`` of :func:`retime_duration`.
    via_limit : float
        Largest peak acceleration the plan may have with the via-points (time units;
        docs/method.md §5.10).  A plan above it is made again without them.

    Returns
    -------
    tuple
        ``(W_r, W, P, T, via_kept)``: the remainder's prior weights, the weights and ``P``
        after its constraints, its duration, and whether the via-points are in the plan.
    """
    W_r = remainder_weights(basis, W, min(max(s_now, 0.0), 1.0), grid)

    def plan(T: float, batches: list[Batch]) -> tuple[FloatArray, FloatArray]:
        Wp, Pp = W_r.copy(), P0.copy()
        rls_update(Wp, Pp, *endpoints(1.0 / T))
        for batch in batches:
            rls_update(Wp, Pp, *batch)
        return Wp, Pp

    def peak(T: float, batches: list[Batch]) -> float:
        return peak_acceleration(ddphi_grid, plan(T, batches)[0], KsT)

    t_left, t_max, a_ref, t_min = timing
    T = retime_duration(lambda T: peak(T, via), t_left, t_max, a_ref, t_min)
    if via and peak(T, via) / (T * T) > via_limit:  # the carried points cannot be met
        via = []
        T = retime_duration(lambda T: peak(T, via), t_left, t_max, a_ref, t_min)
        W_new, P_new = plan(T, via)
        return W_r, W_new, P_new, T, False
    W_new, P_new = plan(T, via)
    return W_r, W_new, P_new, T, True
