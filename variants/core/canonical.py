"""Phase (canonical) systems.

:class:`CanonicalSystem` is the paper's eq. (5)::

    s'' = d1 (sdot_d - sdot)              for s < s_f
    s'' = -d2 sdot - k2 (s - s_f)         for s >= s_f

with ``s(0) = 0`` and ``sdot(0) = sdot_d = 1/T_f`` (docs/method.md §5.2: d1 = 30,
d2 = 100, k2 = 2000).  Both branches are linear, so each step is integrated in
closed form: while ``s < s_f`` the first-order speed law has an exponential
solution (``s = t/T_f`` exactly when ``sdot = sdot_d``); the crossing instant
is found inside the step and the overdamped tail is propagated with the exact
2x2 transition matrix (in closed form from the tail's eigenvalues).  The step is
the compiled :func:`phase_step` on the state vector :attr:`CanonicalSystem.x`, which the
compiled control cycles advance directly.  Reverse execution runs the same law mirrored, from
``s = 1`` towards ``s_f = 0`` with ``sdot_d = -1/T_f``.

:class:`LinearPhase` is ``s = t/T`` (``sdot = 1/T``, ``s'' = 0``), used by the
gmp_lib baselines and Fig. 2's DMP++ reference (docs/method.md §2, §5.2).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled.phase import PHASE, phase_law, phase_step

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
        #: ``[s, sdot, sddot, sdot_d, s_f, sign, d1, d2, k2]``: the fields of
        #: :data:`~dmpbench.variants.compiled.phase.PHASE`.
        self.x = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, self.d1, self.d2, self.k2])

    @property
    def s(self) -> float:
        """Current phase."""
        return float(self.x[PHASE.s])

    @s.setter
    def s(self, value: float) -> None:
        self.x[PHASE.s] = value

    @property
    def sdot(self) -> float:
        """Current phase speed."""
        return float(self.x[PHASE.sdot])

    @sdot.setter
    def sdot(self, value: float) -> None:
        self.x[PHASE.sdot] = value

    @property
    def sddot(self) -> float:
        """Current phase acceleration."""
        return float(self.x[PHASE.sddot])

    @sddot.setter
    def sddot(self, value: float) -> None:
        self.x[PHASE.sddot] = value

    @property
    def sdot_d(self) -> float:
        """Desired phase speed ``±1/T_f``."""
        return float(self.x[PHASE.sdot_d])

    @property
    def s_f(self) -> float:
        """Final phase (1 forward, 0 reverse)."""
        return float(self.x[PHASE.s_f])

    def reset(self, duration: float, s0: float = 0.0, reverse: bool = False) -> None:
        """Start a motion of ``duration`` seconds from phase ``s0``.

        Forward: towards ``s_f = 1`` with ``sdot_d = 1/duration``.  Reverse:
        towards ``s_f = 0`` with ``sdot_d = -1/duration``.
        """
        sign = -1.0 if reverse else 1.0
        x = self.x
        x[PHASE.sign] = sign
        x[PHASE.s_f] = 0.0 if reverse else 1.0
        x[PHASE.sdot_d] = sign / duration
        x[PHASE.s] = float(s0)
        x[PHASE.sdot] = x[PHASE.sdot_d]
        x[PHASE.sddot] = phase_law(x, x[PHASE.s], x[PHASE.sdot])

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

    def step(self, dt: float) -> None:
        """Advance the phase by ``dt`` seconds (exact for both branches)."""
        phase_step(self.x, float(dt))


class LinearPhase:
    """``s = t / T`` with constant ``sdot = 1/T`` and ``sddot = 0`` (no clamping).

    Its state vector :attr:`x` has the layout of :attr:`CanonicalSystem.x`
    (``x[PHASE.s], x[PHASE.sdot], x[PHASE.sddot]``), so code reading a phase reads either.
    """

    def __init__(self) -> None:
        self.x = np.zeros(PHASE.k2 + 1)
        self._t = 0.0
        self._T = 1.0
        self._s0 = 0.0

    @property
    def s(self) -> float:
        """Current phase."""
        return float(self.x[PHASE.s])

    @property
    def sdot(self) -> float:
        """Phase speed ``±1/T``."""
        return float(self.x[PHASE.sdot])

    @property
    def sddot(self) -> float:
        """Phase acceleration (0)."""
        return 0.0

    def reset(self, duration: float, s0: float = 0.0, reverse: bool = False) -> None:
        """Start a motion of ``duration`` seconds from ``s0`` (decreasing if ``reverse``)."""
        self._T = duration
        self._t = 0.0
        self._s0 = float(s0)
        self.x[PHASE.sdot] = (-1.0 if reverse else 1.0) / duration
        self.x[PHASE.s] = self._s0

    def step(self, dt: float) -> None:
        """Advance the phase by ``dt`` seconds."""
        self._t += dt
        self.x[PHASE.s] = self._s0 + self._t * self.x[PHASE.sdot]
