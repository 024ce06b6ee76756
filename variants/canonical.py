"""Phase (canonical) systems.

:class:`CanonicalSystem` is the paper's eq. (5)::

    s'' = d1 (sdot_d - sdot)              for s < s_f
    s'' = -d2 sdot - k2 (s - s_f)         for s >= s_f

with ``s(0) = 0`` and ``sdot(0) = sdot_d = 1/T_f`` (docs/method.md §5.2: d1 = 30,
d2 = 100, k2 = 2000).  Both branches are linear, so each step is integrated in
closed form: while ``s < s_f`` the first-order speed law has an exponential
solution (``s = t/T_f`` exactly when ``sdot = sdot_d``); the crossing instant
is found inside the step and the overdamped tail is propagated with the exact
2x2 transition matrix.  Reverse execution runs the same law mirrored, from
``s = 1`` towards ``s_f = 0`` with ``sdot_d = -1/T_f``.

:class:`LinearPhase` is ``s = t/T`` (``sdot = 1/T``, ``s'' = 0``), used by the
gmp_lib baselines and Fig. 2's DMP++ reference (docs/method.md §2, §5.2).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def _tail_transition(d2: float, k2: float, tau: float) -> tuple[float, float, float, float]:
    from scipy.linalg import expm

    a = expm(np.array([[0.0, 1.0], [-k2, -d2]]) * tau)
    return float(a[0, 0]), float(a[0, 1]), float(a[1, 0]), float(a[1, 1])


#: Largest phase overshoot past ``s_f`` accepted at :meth:`CanonicalSystem.check_duration`.
MAX_PHASE_OVERSHOOT = 0.05


def _tail_peak(d2: float, k2: float) -> float:
    """Peak ``max_t x(t)`` of ``x'' = -d2 x' - k2 x``, ``x(0) = 0``, ``x'(0) = 1`` (closed form)."""
    a = 0.5 * d2
    disc = a * a - k2
    if disc > 0:  # overdamped: roots r1 > r2
        q = math.sqrt(disc)
        r1, r2 = -a + q, -a - q
        t = math.log(r2 / r1) / (r1 - r2)
        return (math.exp(r1 * t) - math.exp(r2 * t)) / (r1 - r2)
    if disc == 0:
        return 1.0 / (a * math.e)
    w = math.sqrt(-disc)
    t = math.atan2(w, a) / w
    return math.exp(-a * t) * math.sin(w * t) / w


def canonical_gains(d1: float, d2: float, k2: float) -> tuple[float, float, float]:
    """Validated gains ``(d1, d2, k2)`` of eq. (5).

    Raises
    ------
    ValueError
        Unless every gain is a finite number > 0 (the message names it).
    """
    for name, v in (("d1", d1), ("d2", d2), ("k2", k2)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"canonical system gain {name} must be > 0, got {v!r}")
    return float(d1), float(d2), float(k2)


class CanonicalSystem:
    """The phase dynamics of eq. (5), integrated exactly.

    Parameters
    ----------
    d1 : float
        Speed-tracking gain while ``s`` has not reached ``s_f``.
    d2, k2 : float
        Damping and stiffness of the tail that settles ``s`` at ``s_f``.

    Attributes
    ----------
    s, sdot, sddot : float
        Current phase, phase speed and phase acceleration.
    """

    def __init__(self, d1: float = 30.0, d2: float = 100.0, k2: float = 2000.0) -> None:
        self.d1, self.d2, self.k2 = canonical_gains(d1, d2, k2)
        self.s = 0.0
        self.sdot = 0.0
        self.sddot = 0.0
        self.sdot_d = 0.0
        self.s_f = 1.0
        self._sign = 1.0

    def reset(self, duration: float, s0: float = 0.0, reverse: bool = False) -> None:
        """Start a motion of ``duration`` seconds from phase ``s0``.

        Forward: towards ``s_f = 1`` with ``sdot_d = 1/duration``.  Reverse:
        towards ``s_f = 0`` with ``sdot_d = -1/duration``.
        """
        self._sign = -1.0 if reverse else 1.0
        self.s_f = 0.0 if reverse else 1.0
        self.sdot_d = self._sign / duration
        self.s = float(s0)
        self.sdot = self.sdot_d
        self.sddot = self._law(self.s, self.sdot)

    def check_duration(self, duration: float) -> None:
        """Refuse a duration so short that the tail overshoots ``s_f`` by more than 5 %.

        The phase reaches ``s_f`` with speed ``1/duration``; the tail (linear)
        then overshoots by ``c / duration`` (``c`` = the peak of its unit-speed
        response, 7.6e-3 s for (100, 2000)), and the reference would be
        evaluated far outside [0, 1] (measured: VMP passed |y| = 6.6e4 for
        ``T_f = 1`` ms, 5e9 for 0.1 ms).

        Raises
        ------
        ValueError
            Giving the shortest accepted duration.
        """
        c = _tail_peak(self.d2, self.k2)
        if c / duration > MAX_PHASE_OVERSHOOT:
            raise ValueError(
                f"duration {duration:.4g} s is too short for the canonical system "
                f"(d2={self.d2:g}, k2={self.k2:g}): the phase would overshoot 1 by "
                f"{c / duration:.3g} (at most {MAX_PHASE_OVERSHOOT:g}); use a duration "
                f">= {c / MAX_PHASE_OVERSHOOT:.4g} s"
            )

    def shortest_duration(self) -> float:
        """The shortest duration :meth:`check_duration` accepts (0.152 s for (100, 2000))."""
        return _tail_peak(self.d2, self.k2) / MAX_PHASE_OVERSHOOT

    def _in_tail(self, s: float) -> bool:
        return self._sign * (s - self.s_f) >= 0.0

    def _law(self, s: float, sdot: float) -> float:
        if self._in_tail(s):
            return -self.d2 * sdot - self.k2 * (s - self.s_f)
        return self.d1 * (self.sdot_d - sdot)

    def _drive(self, s0: float, v0: float, tau: float) -> tuple[float, float]:
        if v0 == self.sdot_d:
            return s0 + v0 * tau, v0
        e = math.exp(-self.d1 * tau)
        dv = v0 - self.sdot_d
        return s0 + self.sdot_d * tau + dv * (1.0 - e) / self.d1, self.sdot_d + dv * e

    def _tail(self, s0: float, v0: float, tau: float) -> tuple[float, float]:
        a, b, c, d = _tail_transition(self.d2, self.k2, tau)
        x0 = s0 - self.s_f
        return self.s_f + a * x0 + b * v0, c * x0 + d * v0

    def step(self, dt: float) -> None:
        """Advance the phase by ``dt`` seconds (exact for both branches)."""
        s, v = self.s, self.sdot
        if not self._in_tail(s):
            s1, v1 = self._drive(s, v, dt)
            if self._in_tail(s1):
                if v == self.sdot_d:
                    tau = (self.s_f - s) / v
                else:
                    from scipy.optimize import brentq

                    tau = brentq(lambda x: self._drive(s, v, x)[0] - self.s_f, 0.0, dt)
                _, vc = self._drive(s, v, tau)
                s1, v1 = self._tail(self.s_f, vc, dt - tau)
            s, v = s1, v1
        else:
            s, v = self._tail(s, v, dt)
        self.s, self.sdot = s, v
        self.sddot = self._law(s, v)


class LinearPhase:
    """``s = t / T`` with constant ``sdot = 1/T`` and ``sddot = 0`` (no clamping)."""

    def __init__(self) -> None:
        self.s = 0.0
        self.sdot = 0.0
        self.sddot = 0.0
        self._t = 0.0
        self._T = 1.0
        self._s0 = 0.0

    def reset(self, duration: float, s0: float = 0.0, reverse: bool = False) -> None:
        """Start a motion of ``duration`` seconds from ``s0`` (decreasing if ``reverse``)."""
        self._T = duration
        self._t = 0.0
        self._s0 = float(s0)
        self.sdot = (-1.0 if reverse else 1.0) / duration
        self.s = self._s0

    def step(self, dt: float) -> None:
        """Advance the phase by ``dt`` seconds."""
        self._t += dt
        self.s = self._s0 + self._t * self.sdot
