"""The compiled DMP++ control cycle (docs/method.md §5.9-§5.11, §5.13; paper eqs. (1), (12)-(15)).

One call of :func:`online_cycle` is one control cycle of the online execution:

1. the current-state constraints (11e): position and velocity at ``(s, sdot)``
   and acceleration at the previous ``(s_prev, sdot_prev, 0)``, valued with the
   current weights, so only ``P`` changes (eq. (14b));
2. a goal change: the paper's final-position replacement ``W += P phi(1) dz^T / eps_f``
   (Theorem 5), after predicting its effect (:func:`~.late_goal.paper_update_effect`)
   when late moves are re-timed;
3. eq. (1) with the updated weights, explicit Euler (in equal sub-steps beyond the
   stable step) and the exact phase step.

It stops after step 1 and reports :data:`NEEDS_RETIME` when the prediction says the
remainder must be re-timed (done in Python, rarely); the caller then re-times and
calls :func:`advance`.  Modes that need Python (the constraint ledger, the measured
robot state) call the same pieces one by one.

The execution's data live in a few packed arrays owned by
:class:`~dmpbench.variants.dmp_pp.primitive.DMPPlusPlus` (numba's call costs ~0.1 µs per array
argument): ``vec`` holds the ``n``-vectors (:data:`VEC`) and then ``K_s^T`` and ``K_s^-T``
(``n`` rows each), ``cfg`` the scalars of the execution (:data:`CFG`: constants, the time
and the previous phase), then the ``3 x 3`` innovation matrix's scratch and the norms of
the acceleration rows ahead, and ``kern`` the ``N``-rows (:data:`KERN`: kernel rows,
centres and the state update's scratch), then the rows whose products with ``W`` are the
reference's accelerations ahead (docs/method.md §5.13).  Nothing is allocated per cycle.
The layouts are declared once (:class:`~.layout.Layout`); the Python side indexes them by
name (``VEC.goal``), never by these constants.
"""

from __future__ import annotations

import math

from ..interface import FloatArray
from .basis import gaussian_rows
from .entry_points import ARRAY1, ARRAY2, BOOL, FLOAT, signature
from .jit import jit
from .late_goal import FOLLOWS, paper_update_effect
from .layout import Layout
from .phase import PHASE_S, PHASE_SDDOT, PHASE_SDOT, phase_step
from .rls import replace_value, satisfied_symmetric, symmetric_product
from .substeps import MAX_SUBSTEPS

#: Rows of ``vec``: position, velocity, acceleration (eq. (1) at the current state), goal in
#: weight space, undelivered goal moves (§5.13), start, demo start, ``K (y0 - K_s yhat_d0)``,
#: the requested goal (task space) and its weight-space image, then scratch: the goal's
#: move ``dz``, the undelivered moves after it and ``f = W^T row``.  ``K_s^T`` and
#: ``K_s^-T`` follow as the array's last ``2 n`` rows.
VEC = Layout(
    "vec",
    ("y", "dy", "acc", "gw", "undelivered", "y0", "yd0", "k_offset", "goal", "gw_new")
    + ("dz", "left", "f"),
    "V_",
)
V_Y, V_DY, V_ACC, V_GW, V_UNDELIVERED, V_Y0, V_YD0, V_K_OFFSET, V_GOAL, V_GW_NEW = VEC.indices[:10]
V_DZ, V_LEFT, V_F = VEC.indices[10:]
#: First row of ``K_s^T`` in ``vec`` (``K_s^-T`` starts ``n`` rows later).
V_KS = len(VEC)

#: Entries of ``cfg``: gains, the state constraints' ε (p, v, a), the final position's ε,
#: ``late_goal_tol``, ``a_ref``, the stable Euler step, flags, the prior grid's size, the
#: Gaussian kernels' ``h, eps, truncate, s_min, s_max`` (``eps_f .. a_ref`` are the
#: ``limits`` of :func:`~.late_goal.paper_update_effect`), then the time and the previous
#: phase and phase speed.  The ``3 x 3`` scratch of the state update follows, then the
#: acceleration rows' norms (:data:`CFG_SIZE` entries before them).
CFG = Layout(
    "cfg",
    ("k", "d", "eps_p", "eps_v", "eps_a", "eps_f", "tol", "a_ref", "h_max")
    + ("identity", "retime", "grid", "h", "neps", "trunc", "smin", "smax")
    + ("t", "s_prev", "sdot_prev"),
    "C_",
)
(C_K, C_D, C_EPS_P, C_EPS_V, C_EPS_A, C_EPS_F, C_TOL, C_A_REF, C_H_MAX) = CFG.indices[:9]
(C_IDENTITY, C_RETIME, C_GRID, C_H, C_NEPS, C_TRUNC, C_SMIN, C_SMAX) = CFG.indices[9:17]
C_T, C_S_PREV, C_SDOT_PREV = CFG.indices[17:]
#: First entry of the innovation matrix's scratch, and of the acceleration rows' norms
#: (``cfg[CFG_SIZE + j]`` is the largest norm of the rows from ``j`` on).
C_S = len(CFG)
CFG_SIZE = C_S + 9

#: Rows of ``kern``: ``[phi; phi'; phi''; phi''_prev; phi(1)]``, the kernel centres, then
#: scratch: the state constraints' rows ``H^T``, ``(P H)^T``, ``G^T`` (3 each),
#: ``P phi(1)`` and eq. (1)'s row ``c^T [phi; phi'; phi'']``.  The acceleration rows
#: (``phi'' sdot^2`` on the prior grid, the phase tail's braking at ``s = 1``) follow.
KERN = Layout(
    "kern",
    ("phi", "dphi", "ddphi", "ddphi_prev", "phi1", "centers")
    + (("ht", 3), ("pht", 3), ("gt", 3), "ph", "row"),
    "R_",
)
R_PHI, R_DPHI, R_DDPHI, R_DDPHI_PREV, R_PHI1, R_CENTERS = KERN.indices[:6]
R_HT, R_PHT, R_GT, R_PH, R_ROW = KERN.indices[6:]
#: First acceleration row in ``kern``.
R_REST = len(KERN)

#: :func:`online_cycle` results besides 0 (the cycle is done).
NEEDS_RETIME = 1


@jit(signatures=(signature(ARRAY2, ARRAY1, FLOAT),))
def kernel_rows(kern: FloatArray, cfg: FloatArray, s: float) -> None:
    """``kern[R_PHI:R_DDPHI+1] = [phi; phi'; phi''](s)`` (docs/method.md §1)."""
    gaussian_rows(
        s,
        kern[R_CENTERS],
        cfg[C_H],
        cfg[C_NEPS],
        cfg[C_TRUNC],
        cfg[C_SMIN],
        cfg[C_SMAX],
        2,
        kern[R_PHI : R_DDPHI + 1],
    )


@jit(signatures=(signature(ARRAY2, ARRAY1, ARRAY1),))
def state_rows(kern: FloatArray, phase: FloatArray, cfg: FloatArray) -> None:
    """Rows ``H^T`` of the current-state constraints (11e) into ``kern[R_HT:R_HT+3]``.

    ``phi(s)``, ``phi'(s) sdot`` and ``phi''(s_prev) sdot_prev^2`` (the acceleration
    at the previous phase, with ``sddot = 0``: docs/method.md §5.9).
    """
    sd = phase[PHASE_SDOT]
    sp2 = cfg[C_SDOT_PREV] * cfg[C_SDOT_PREV]
    for j in range(kern.shape[1]):
        kern[R_HT, j] = kern[R_PHI, j]
        kern[R_HT + 1, j] = kern[R_DPHI, j] * sd
        kern[R_HT + 2, j] = kern[R_DDPHI_PREV, j] * sp2


@jit(signatures=(signature(ARRAY2, ARRAY2, ARRAY1, ARRAY1),))
def state_update(P: FloatArray, kern: FloatArray, cfg: FloatArray, phase: FloatArray) -> int:
    """The current-state constraints (11e), valued with the current weights: only ``P`` changes.

    Their rows (:func:`state_rows`) stay in ``kern[R_HT:R_HT+3]``; eq. (14b) with
    the state constraints' ε (:func:`~.rls.satisfied_symmetric`).  Returns the
    solve's ``info``.
    """
    state_rows(kern, phase, cfg)
    S = cfg[C_S : C_S + 9].reshape((3, 3))
    return satisfied_symmetric(
        P,
        kern[R_HT : R_HT + 3],
        cfg[C_EPS_P : C_EPS_A + 1],
        kern[R_PHT : R_PHT + 3],
        kern[R_GT : R_GT + 3],
        S,
    )


@jit(signatures=(signature(ARRAY2, ARRAY1, ARRAY1),))
def remember_phase(kern: FloatArray, phase: FloatArray, cfg: FloatArray) -> None:
    """The current phase becomes the previous one of the next cycle."""
    cfg[C_S_PREV] = phase[PHASE_S]
    cfg[C_SDOT_PREV] = phase[PHASE_SDOT]
    for j in range(kern.shape[1]):
        kern[R_DDPHI_PREV, j] = kern[R_DDPHI, j]


@jit
def _to_weight_space(z: FloatArray, vec: FloatArray, out: FloatArray) -> None:
    """``out = K_s^-1 (z - y0) + yhat_d0`` (positions to weight space)."""
    n = z.shape[0]
    for j in range(n):
        acc = vec[V_YD0, j]
        for i in range(n):
            acc += (z[i] - vec[V_Y0, i]) * vec[V_KS + n + i, j]
        out[j] = acc


@jit(signatures=(signature(ARRAY2, ARRAY2, ARRAY2, ARRAY2, ARRAY1, ARRAY1),))
def change_goal(
    W: FloatArray,
    P: FloatArray,
    kern: FloatArray,
    vec: FloatArray,
    cfg: FloatArray,
    phase: FloatArray,
) -> int:
    """The goal ``vec[V_GOAL]``: the paper's final-position replacement, or a re-timing verdict.

    With ``cfg[C_RETIME]`` the replacement's effect is predicted first
    (docs/method.md §5.13); a verdict other than ``FOLLOWS`` is returned without
    changing anything but ``vec[V_GW_NEW]`` (the goal in weight space).
    """
    gw = vec[V_GW_NEW]
    _to_weight_space(vec[V_GOAL], vec, gw)
    n = gw.shape[0]
    dz = vec[V_DZ]  # ~0 for the same goal sent again (rounding): nothing undelivered, no jump
    for d in range(n):
        dz[d] = gw[d] - vec[V_GW, d]
    Ph = kern[R_PH]
    if cfg[C_RETIME] == 0.0:
        symmetric_product(P, kern[R_PHI1], Ph)
    else:
        sd = phase[PHASE_SDOT]
        first = math.ceil(min(phase[PHASE_S], 1.0) * (cfg[C_GRID] - 1.0))  # grid phases >= s
        left = vec[V_LEFT]
        verdict = paper_update_effect(
            W,
            P,
            kern[R_PHI1],
            dz,
            vec[V_UNDELIVERED],
            kern[R_PHI : R_DDPHI + 1],
            (cfg[C_K], cfg[C_D] * sd + phase[PHASE_SDDOT], sd * sd),
            kern[R_REST + first :],
            cfg[CFG_SIZE + first],
            vec[V_KS : V_KS + n],
            cfg[C_IDENTITY] != 0.0,
            cfg[C_EPS_F : C_A_REF + 1],
            Ph,
            left,
        )
        if verdict != FOLLOWS:
            return verdict
        for d in range(n):
            vec[V_UNDELIVERED, d] = left[d]
    replace_value(W, Ph, dz, cfg[C_EPS_F])
    for d in range(n):
        vec[V_GW, d] = gw[d]
    return FOLLOWS


@jit(signatures=(signature(ARRAY2, ARRAY2, ARRAY2, ARRAY1, ARRAY1),))
def acceleration(
    W: FloatArray,
    kern: FloatArray,
    vec: FloatArray,
    cfg: FloatArray,
    phase: FloatArray,
) -> None:
    """Eq. (1) at the current state into ``vec[V_ACC]``: ``y_s'' + D (y_s' - y') + K (y_s - y)``.

    With ``f^(k) = W^T phi^(k)`` the reference terms combine into one row:
    ``K y_s + D y_s' + y_s'' = K_s (c^T [f; f'; f'']) + K offset`` with
    ``c = (K, D sdot + sddot, sdot^2)``.
    """
    K, D = cfg[C_K], cfg[C_D]
    sd = phase[PHASE_SDOT]
    c0, c1, c2 = K, D * sd + phase[PHASE_SDDOT], sd * sd
    N, n = W.shape
    row = kern[R_ROW]
    for j in range(N):
        row[j] = c0 * kern[R_PHI, j] + c1 * kern[R_DPHI, j] + c2 * kern[R_DDPHI, j]
    f = vec[V_F]
    for d in range(n):
        acc = 0.0
        for j in range(N):
            acc += row[j] * W[j, d]
        f[d] = acc
    identity = cfg[C_IDENTITY] != 0.0
    for d in range(n):
        fd = f[d]
        if not identity:
            fd = 0.0
            for i in range(n):
                fd += f[i] * vec[V_KS + i, d]
        vec[V_ACC, d] = fd + vec[V_K_OFFSET, d] - D * vec[V_DY, d] - K * vec[V_Y, d]


@jit
def _euler(vec: FloatArray, h: float) -> None:
    """``y += h y'``, then ``y' += h y''`` (explicit Euler with the old values)."""
    for d in range(vec.shape[1]):
        vec[V_Y, d] += h * vec[V_DY, d]
        vec[V_DY, d] += h * vec[V_ACC, d]


@jit(signatures=(signature(ARRAY2, ARRAY2, ARRAY2, ARRAY1, ARRAY1, ARRAY2, BOOL, FLOAT),))
def advance(
    W: FloatArray,
    kern: FloatArray,
    vec: FloatArray,
    cfg: FloatArray,
    phase: FloatArray,
    out: FloatArray,
    acc_valid: bool,
    dt: float,
) -> None:
    """Eq. (1) with the current weights, Euler and phase steps (docs/method.md §5.11).

    ``vec[V_ACC]`` is the acceleration of the current state unless ``acc_valid`` is
    False (the weights changed).  A ``dt`` beyond the stable Euler step ``cfg[C_H_MAX]``
    is integrated in equal sub-steps with the weights of this cycle.  Afterwards
    ``vec[V_ACC]`` is the acceleration at the new state (applied at the next step
    unless the weights change), and ``out`` (3, n) holds ``y, y', y''``.
    """
    if not acc_valid:
        acceleration(W, kern, vec, cfg, phase)
    h_max = cfg[C_H_MAX]
    if dt > MAX_SUBSTEPS * h_max:  # Variant.step refuses it first (Variant.max_step)
        raise ValueError("dt needs more than MAX_SUBSTEPS Euler sub-steps")
    n_sub = 1 if dt <= h_max else math.ceil(dt / h_max)
    if n_sub > 1:
        t_end, h = cfg[C_T] + dt, dt / n_sub
        for _ in range(n_sub - 1):
            _euler(vec, h)
            phase_step(phase, h)
            cfg[C_T] += h
            kernel_rows(kern, cfg, phase[PHASE_S])
            acceleration(W, kern, vec, cfg, phase)
        dt, cfg[C_T] = h, t_end - h
    _euler(vec, dt)
    phase_step(phase, dt)
    cfg[C_T] += dt
    kernel_rows(kern, cfg, phase[PHASE_S])
    acceleration(W, kern, vec, cfg, phase)
    for k in range(3):
        for d in range(vec.shape[1]):
            out[k, d] = vec[V_Y + k, d]


@jit(
    signatures=(
        signature(
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY1,
            ARRAY1,
            ARRAY1,
            ARRAY2,
            BOOL,
            FLOAT,
        ),
    )
)
def online_cycle(
    W: FloatArray,
    P: FloatArray,
    kern: FloatArray,
    vec: FloatArray,
    cfg: FloatArray,
    phase: FloatArray,
    goal: FloatArray,
    out: FloatArray,
    acc_valid: bool,
    dt: float,
) -> int:
    """One control cycle (module docstring): state constraints, goal, then :func:`advance`.

    ``goal`` (n,) is the moved goal, or empty when the goal did not move.  ``out``
    (3, n) receives ``y, y', y''`` of the new state.  Returns 0 when done,
    :data:`NEEDS_RETIME` (state constraints applied, goal not applied, not advanced)
    or ``-info`` of a singular innovation matrix.
    """
    info = state_update(P, kern, cfg, phase)
    if info != 0:
        return -info
    remember_phase(kern, phase, cfg)
    if goal.shape[0] != 0:
        if goal.shape[0] != vec.shape[1]:
            raise ValueError("online_cycle: the goal has another length than the state")
        for d in range(goal.shape[0]):
            vec[V_GOAL, d] = goal[d]
        if change_goal(W, P, kern, vec, cfg, phase) != FOLLOWS:
            return NEEDS_RETIME
        acc_valid = False
    advance(W, kern, vec, cfg, phase, out, acc_valid, dt)
    return 0
