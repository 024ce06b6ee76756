"""The plant a scenario may declare between the variant's command and the measurement.

A :class:`Plant` is data (docs/method-scenarios.md §9): how the robot follows the
commanded position (perfect tracking, or a first-order lag), the perturbations
it suffers (a hold, pushes), how a held robot rejoins the command when it is
released, and the bound of the noise on its measured position.
The runner (:mod:`dmpbench.engine.plant`) simulates it; a scenario without a
plant is executed open loop with perfect tracking, as before plants existed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Plant"]


def _non_negative(value: float, what: str) -> float:
    x = float(value)
    if not (math.isfinite(x) and x >= 0.0):
        raise ValueError(f"plant: {what} must be finite and >= 0, got {value!r}")
    return x


@dataclass(frozen=True)
class Plant:
    """The robot between command and measurement.

    Attributes
    ----------
    lag : float
        Time constant [s] of the first-order tracking ``tau x' = c - x`` (0:
        perfect tracking, the robot is where it is commanded).
    hold_start : float, optional
        Time [s] from which the robot is blocked (its position frozen).
    hold_duration : float
        How long [s] the hold lasts (needs ``hold_start``).
    release : float
        Time constant [s] of the release of a hold by a perfectly tracking robot
        (``lag = 0``): the tracking error it was left with decays as a critically
        damped second-order system, the robot starting from rest
        (docs/method-scenarios.md §9.1).  0: the robot is back on the command at
        the first sample after the hold.  Needs a hold, and ``lag = 0`` (a lagging
        robot rejoins with its lag).
    push_times : tuple of float
        Times [s] at which ``push_offset`` is added to the robot's position; the
        robot then returns to the command with its tracking (at once for
        ``lag = 0``).
    push_offset : tuple of float, optional
        The displacement of each push [m] (needed by ``push_times``).
    noise : float
        Bound [m] of the uniform noise on each measured coordinate (the executed
        position itself is not noisy).
    seed : int
        Seed of the noise.
    """

    lag: float = 0.0
    hold_start: float | None = None
    hold_duration: float = 0.0
    release: float = 0.0
    push_times: tuple[float, ...] = ()
    push_offset: tuple[float, ...] | None = None
    noise: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        _non_negative(self.lag, "lag")
        _non_negative(self.hold_duration, "hold_duration")
        _non_negative(self.noise, "noise")
        if self.hold_start is not None:
            _non_negative(self.hold_start, "hold_start")
            if self.hold_duration <= 0.0:
                raise ValueError("plant: a hold needs hold_duration > 0")
        elif self.hold_duration > 0.0:
            raise ValueError("plant: hold_duration given without hold_start")
        if _non_negative(self.release, "release") > 0.0:
            if self.hold_start is None:
                raise ValueError("plant: release given without a hold (hold_start)")
            if self.lag > 0.0:
                raise ValueError(
                    "plant: release applies to a perfectly tracking robot (lag = 0); "
                    "a lagging robot rejoins the command with its lag"
                )
        object.__setattr__(self, "push_times", tuple(float(t) for t in self.push_times))
        for t in self.push_times:
            _non_negative(t, "a push time")
        if self.push_times and not self.push_offset:
            raise ValueError("plant: push_times need a push_offset")
        if self.push_times and self.release > 0.0:
            raise ValueError(
                "plant: a push cannot be combined with a released hold (release > 0): the "
                "release law tracks the command and would undo the push one sample later"
            )
        if self.push_offset is not None:
            offset = tuple(float(v) for v in self.push_offset)
            if not all(math.isfinite(v) for v in offset):
                raise ValueError(f"plant: push_offset must be finite, got {self.push_offset!r}")
            object.__setattr__(self, "push_offset", offset)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ValueError(f"plant: seed must be an integer, got {self.seed!r}")

    @property
    def perturbed(self) -> bool:
        """True when a hold or a push happens (lag and noise act throughout)."""
        return self.hold_start is not None or bool(self.push_times)

    @property
    def perturbation_end(self) -> float:
        """When the last hold or push is over [s] (0 for a lag or noise alone)."""
        ends = [t for t in self.push_times]
        if self.hold_start is not None:
            ends.append(self.hold_start + self.hold_duration)
        return max(ends, default=0.0)

    def held(self, t: float, dt: float) -> bool:
        """True when the robot is blocked at time ``t`` (``dt``: the control period)."""
        if self.hold_start is None:
            return False
        tol = 1e-9 * max(dt, 1e-12)
        return self.hold_start - tol <= t < self.hold_start + self.hold_duration - tol
