"""Simulation of a scenario's :class:`~dmpbench.scenarios.plant.Plant` in the run loop.

The runner steps the variant with the plant's measured position and velocity
(``step(dt, y_measured, dy_measured)``) and the plant follows each new command
(docs/method-scenarios.md §9.1): held, it stays where it is; otherwise it tracks
with its first-order lag (exactly discretised for a command held over the
step, ``x += (1 - exp(-dt/lag)) (c - x)``) or, for ``lag = 0``, is at the
command, but for the decaying error of a released hold (:func:`release_error`);
a push adds its offset at the first sample at or after its time.  The
executed trajectory is the plant's positions, with velocities and
accelerations by central differences (one-sided at the ends).
"""

from __future__ import annotations

import math

import numpy as np

from ..scenarios.plant import Plant
from ..variants import FloatArray, State, Trajectory


def release_error(
    time_constant: float, error: FloatArray, rate: FloatArray, elapsed: float
) -> FloatArray:
    """The tracking error ``c - x`` a time ``elapsed`` after a hold's release.

    The robot, at rest and ``error`` away from the command when released, rejoins
    it as a critically damped second-order system of ``time_constant`` ``T_r``
    (``omega = 1/T_r``): the error obeys ``e'' + 2 omega e' + omega^2 e = 0`` with
    ``e(0) = error`` and ``e'(0) = rate``, the command's velocity (the robot's is 0),
    so ``e(t) = (e(0) + (e'(0) + omega e(0)) t) exp(-omega t)``, exactly.  It is the
    response of a servo with velocity and acceleration feed-forward and gains
    ``omega^2``, ``2 omega``, whatever the command does meanwhile
    (docs/method-scenarios.md §9.1).
    """
    omega = 1.0 / time_constant
    return (error + (rate + omega * error) * elapsed) * math.exp(-omega * elapsed)


class PlantRun:
    """One execution of ``plant`` from ``y0`` at control period ``dt``."""

    def __init__(self, plant: Plant, y0: FloatArray, dt: float) -> None:
        self.plant = plant
        self.dt = dt
        self.x = np.array(y0, dtype=float)
        n = self.x.shape[0]
        if plant.push_offset is not None and len(plant.push_offset) != n:
            raise ValueError(f"plant: push_offset has {len(plant.push_offset)} values for {n} DoFs")
        self._offset = np.zeros(n) if plant.push_offset is None else np.array(plant.push_offset)
        self._pushes = sorted(plant.push_times)
        self._rng = np.random.default_rng(plant.seed)
        self.positions = [self.x.copy()]
        self._last_h = dt
        self._command = self.x.copy()  # the last command (the robot starts on it, at rest)
        self._command_rate = np.zeros(n)  # its backward difference
        self._was_held = False
        #: (release time, error c - x, its rate) once a hold with ``release > 0`` ended
        self._release: tuple[float, FloatArray, FloatArray] | None = None

    def measured(self) -> FloatArray:
        """The measured position now: the plant's plus bounded uniform noise."""
        if self.plant.noise == 0.0:
            return self.x.copy()
        return self.x + self._rng.uniform(-self.plant.noise, self.plant.noise, self.x.shape)

    def measured_velocity(self) -> FloatArray:
        """The measured velocity now: the backward difference of the robot's last two positions.

        Zero before the first step (the robot starts at rest).  Not noisy: the
        noise is on the measured position only.
        """
        if len(self.positions) < 2:
            return np.zeros_like(self.x)
        return (self.positions[-1] - self.positions[-2]) / self._last_h

    def follow(self, command: FloatArray, t_next: float, h: float) -> FloatArray:
        """Advance over a step of length ``h`` ending at ``t_next`` towards ``command``."""
        plant = self.plant
        command = np.array(command, dtype=float)
        held = plant.held(t_next, self.dt)
        if held:
            self._was_held = True
        elif self._was_held and plant.release > 0.0 and self._release is None:
            # released: from the last held sample, where the robot rests at self.x
            self._release = (t_next - h, self._command - self.x, self._command_rate)
        if not held:
            if self._release is not None:
                t_r, error, rate = self._release
                self.x = command - release_error(plant.release, error, rate, t_next - t_r)
            elif plant.lag > 0.0:
                self.x = self.x + (1.0 - math.exp(-h / plant.lag)) * (command - self.x)
            else:
                self.x = command.copy()
        tol = 1e-9 * self.dt
        while self._pushes and self._pushes[0] <= t_next + tol:
            self._pushes.pop(0)
            self.x = self.x + self._offset
        self.positions.append(self.x.copy())
        self._last_h = h
        self._command_rate = (command - self._command) / h
        self._command = command
        return self.x

    def trajectory(self, states: list[State]) -> Trajectory:
        """The executed trajectory: the plant's positions at the states' times and phases."""
        t = np.array([st.t for st in states], dtype=float)
        y = np.array(self.positions, dtype=float)
        if y.shape[0] < 2:
            zeros = np.zeros_like(y)
            return Trajectory(t=t, s=np.array([st.s for st in states]), y=y, dy=zeros, ddy=zeros)
        dy = np.gradient(y, t, axis=0)
        ddy = np.gradient(dy, t, axis=0)
        s = np.array([st.s for st in states], dtype=float)
        return Trajectory(t=t, s=s, y=y, dy=dy, ddy=ddy)
