"""Adversarial variants that game metrics trusting what a variant reports (test fixtures).

Never registered by the package: tests register them for their own run and
unregister them after (:func:`registered`).

* :class:`ReplayWarp` replays the demo in normalized time with its endpoints
  warped onto the commanded start and goal, and *jumps* by half the goal change
  when the goal moves (then drifts to the new goal), reporting the smooth
  derivatives of the warp: close to the demo on every shape metric, physically
  impossible at the goal change.
* :class:`NoisyReport` executes the same warp (no goal change) with noise on its
  positions while reporting the noise-free, smooth ``dy``/``ddy``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
from dmpbench.variants import Changes, Demo, FloatArray, State, Variant

from dmpbench import variants


class ReplayWarp(Variant):
    """Demo replay in normalized time, endpoints warped, half-goal-change jump on goal moves."""

    name = "test_replay_warp"
    label = "replay-and-warp (test adversary)"
    capabilities = frozenset({"online_goal"})

    def __init__(self, jump_fraction: float = 0.5) -> None:
        super().__init__()
        self.jump_fraction = float(jump_fraction)

    def _fit(self, demo: Demo) -> None:
        self._u = demo.t / demo.t[-1]
        self._yd = demo.y.copy()
        span = demo.t[-1]
        self._vd = demo.dy * span  # d yd / du
        self._ad = demo.ddy * span**2

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._t = 0.0
        self._g = goal.copy()
        self._offset = np.zeros_like(y0)  # the jump, and its drift to the new goal
        self._drift = np.zeros_like(y0)
        self._u_c = 0.0
        return self._sample()

    def _demo_at(self, u: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        cols = range(self._yd.shape[1])
        y = np.array([np.interp(u, self._u, self._yd[:, i]) for i in cols])
        v = np.array([np.interp(u, self._u, self._vd[:, i]) for i in cols])
        a = np.array([np.interp(u, self._u, self._ad[:, i]) for i in cols])
        return y, v, a

    def _sample(self) -> State:
        T = self._duration
        u = min(self._t / T, 1.0)
        yd, vd, ad = self._demo_at(u)
        d0, dg = self._y0 - self._yd[0], self._g - self._yd[-1]
        y = yd + d0 * (1 - u) + dg * u
        dy = (vd - d0 + dg) / T
        ddy = ad / T**2
        if self._u_c < 1.0:
            r = (u - self._u_c) / (1.0 - self._u_c)
            y = y + self._offset + self._drift * r
            dy = dy + self._drift / ((1.0 - self._u_c) * T)
        else:
            y = y + self._offset
        if u >= 1.0:
            dy, ddy = np.zeros_like(y), np.zeros_like(y)
        return State(self._t, u, y, dy, ddy)

    def _step(self, dt: float, changes: Changes) -> State:
        self._t += dt
        if changes.goal is not None:
            u_c = min(self._t / self._duration, 1.0)
            # the position the warp holds now, then re-aimed at the new goal from here
            before = self._sample().y
            self._g, move = changes.goal.copy(), changes.goal - self._g
            self._u_c, self._offset, self._drift = u_c, np.zeros_like(move), np.zeros_like(move)
            after = self._sample().y  # the plain warp onto the new goal
            jump = self.jump_fraction * move
            self._offset = before + jump - after  # lands half the move away from before
            self._drift = -self._offset  # and drifts to the new goal by the end
        return self._sample()


class NoisyReport(Variant):
    """The warp of :class:`ReplayWarp` with noisy positions and smooth reported derivatives."""

    name = "test_noisy_report"
    label = "noisy positions, smooth report (test adversary)"
    capabilities = frozenset()

    def __init__(self, noise: float = 0.002, seed: int = 0) -> None:
        super().__init__()
        self.noise = float(noise)
        self.seed = int(seed)

    def _fit(self, demo: Demo) -> None:
        self._warp = ReplayWarp().fit(demo)
        self._span = float(np.linalg.norm(np.ptp(demo.y, axis=0)))

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._rng = np.random.default_rng(self.seed)
        return self._noisy(self._warp.start(y0, goal, duration))

    def _noisy(self, st: State) -> State:
        y = st.y + self.noise * self._span * self._rng.standard_normal(st.y.shape)
        return State(st.t, st.s, y, st.dy, st.ddy)

    def _step(self, dt: float, changes: Changes) -> State:
        return self._noisy(self._warp.step(dt))


@contextmanager
def registered(*classes: type[Variant]) -> Iterator[None]:
    """Register ``classes`` as variants for the ``with`` block only."""
    for cls in classes:
        variants.register(cls)
    try:
        yield
    finally:
        for cls in classes:
            variants.unregister(cls.name)
