"""The phase law of eq. (5), compiled: one exact step of the canonical system (docs/method.md §5.2).

The state vector's layout (``PHASE_*``) is declared here, where the compiled code reads
it; :class:`dmpbench.variants.core.canonical.CanonicalSystem` owns the vector and the
control cycles of this package advance it with :func:`phase_step`.
"""

from __future__ import annotations

import math

from ..interface import FloatArray
from .entry_points import ARRAY1, FLOAT, signature
from .jit import jit
from .layout import Layout

#: Entries of the phase state (:attr:`~dmpbench.variants.core.canonical.CanonicalSystem.x`):
#: phase, speed, acceleration, desired speed, final phase, direction and the gains of eq. (5).
PHASE = Layout("phase", ("s", "sdot", "sddot", "sdot_d", "s_f", "sign", "d1", "d2", "k2"), "PHASE_")
(PHASE_S, PHASE_SDOT, PHASE_SDDOT, PHASE_SDOT_D, PHASE_S_F, PHASE_SIGN) = PHASE.indices[:6]
PHASE_D1, PHASE_D2, PHASE_K2 = PHASE.indices[6:]


@jit(signatures=(signature(ARRAY1, FLOAT, FLOAT),))
def phase_law(x: FloatArray, s: float, sdot: float) -> float:
    """``s''`` of eq. (5) at ``(s, sdot)`` for the gains and target in ``x``."""
    if x[PHASE_SIGN] * (s - x[PHASE_S_F]) >= 0.0:
        return -x[PHASE_D2] * sdot - x[PHASE_K2] * (s - x[PHASE_S_F])
    return x[PHASE_D1] * (x[PHASE_SDOT_D] - sdot)


@jit
def _drive(x: FloatArray, s0: float, v0: float, tau: float) -> tuple[float, float]:
    """The speed law ``s'' = d1 (sdot_d - sdot)`` over ``tau`` seconds, in closed form."""
    d1, sdot_d = x[PHASE_D1], x[PHASE_SDOT_D]
    if v0 == sdot_d:
        return s0 + v0 * tau, v0
    e = math.exp(-d1 * tau)
    dv = v0 - sdot_d
    return s0 + sdot_d * tau + dv * (1.0 - e) / d1, sdot_d + dv * e


@jit
def _tail(x: FloatArray, s0: float, v0: float, tau: float) -> tuple[float, float]:
    """The tail ``x'' = -d2 x' - k2 x`` (``x = s - s_f``) over ``tau``: ``exp(A tau) (x, v)``.

    With ``a = d2/2`` and the eigenvalues ``-a ± q`` of ``A = [[0, 1], [-k2, -d2]]``,
    ``q^2 = a^2 - k2``: ``exp(A tau) = e^{-a tau} (C I + S (A + a I))`` with
    ``C = cosh(q tau)``, ``S = sinh(q tau)/q`` (overdamped; ``cos``/``sin`` of
    ``w = sqrt(-q^2)`` underdamped, ``1`` and ``tau`` critically damped).
    """
    d2, k2, s_f = x[PHASE_D2], x[PHASE_K2], x[PHASE_S_F]
    a = 0.5 * d2
    disc = a * a - k2
    if disc > 0.0:
        q = math.sqrt(disc)
        # e^{-a tau} cosh, sinh without overflow: e^{(q - a) tau} (1 ± e^{-2 q tau}) / 2
        ep = math.exp((q - a) * tau)
        em = math.exp((-q - a) * tau)
        c = 0.5 * (ep + em)
        sn = 0.5 * (ep - em) / q
    elif disc < 0.0:
        w = math.sqrt(-disc)
        e = math.exp(-a * tau)
        c = e * math.cos(w * tau)
        sn = e * math.sin(w * tau) / w
    else:
        e = math.exp(-a * tau)
        c = e
        sn = e * tau
    x0 = s0 - s_f
    # exp(A tau) = [[c + a sn, sn], [-k2 sn, c - a sn]]
    return s_f + (c + a * sn) * x0 + sn * v0, -k2 * sn * x0 + (c - a * sn) * v0


@jit
def _crossing(x: FloatArray, s: float, v: float, dt: float) -> float:
    """The instant in ``(0, dt]`` at which the speed law reaches ``s_f`` (safeguarded Newton)."""
    sign, s_f = x[PHASE_SIGN], x[PHASE_S_F]
    lo, hi = 0.0, dt
    tau = dt
    for _ in range(200):
        si, vi = _drive(x, s, v, tau)
        g = sign * (si - s_f)
        if g >= 0.0:
            hi = tau
        else:
            lo = tau
        slope = sign * vi
        nxt = tau - g / slope if slope > 0.0 else 0.5 * (lo + hi)
        if not (lo < nxt < hi):
            nxt = 0.5 * (lo + hi)
        if abs(nxt - tau) <= 4e-16 * dt or hi - lo <= 4e-16 * dt:
            return nxt
        tau = nxt
    return tau


@jit(signatures=(signature(ARRAY1, FLOAT),))
def phase_step(x: FloatArray, dt: float) -> None:
    """Advance the phase state ``x`` (:attr:`CanonicalSystem.x`) by ``dt``, exactly.

    While ``s`` has not reached ``s_f`` the speed law is integrated in closed
    form; a step that crosses ``s_f`` finds the crossing instant and continues
    with the tail's transition for the rest of the step.
    """
    s, v = x[PHASE_S], x[PHASE_SDOT]
    sign, s_f = x[PHASE_SIGN], x[PHASE_S_F]
    if sign * (s - s_f) < 0.0:
        s1, v1 = _drive(x, s, v, dt)
        if sign * (s1 - s_f) >= 0.0:
            if v == x[PHASE_SDOT_D]:
                tau = (s_f - s) / v
            else:
                tau = _crossing(x, s, v, dt)
            vc = _drive(x, s, v, tau)[1]
            s1, v1 = _tail(x, s_f, vc, dt - tau)
        s, v = s1, v1
    else:
        s, v = _tail(x, s, v, dt)
    x[PHASE_S] = s
    x[PHASE_SDOT] = v
    x[PHASE_SDDOT] = phase_law(x, s, v)
