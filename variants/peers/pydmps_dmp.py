"""``pydmps_dmp``: pydmps' ``DMPs_discrete`` (Schaal 2002 / Ijspeert 2013 as DeWolf implements it).

The library's system, with its defaults (``ay = 25``, ``by = ay / 4``,
canonical ``x' = -ax x tau`` with ``ax = 1``, so ``x(T) = e^-1``; Gaussian
kernels; semi-implicit Euler)::

    y'' = tau^2 (ay (by (g - y) - y' / tau) + f),   f = x (g - y0) sum(psi w) / sum(psi)

with the weights divided by the demo's ``g_d - y_d0`` at imitation: the
classical diagonal spatial scaling, like our ``dmp``.  pydmps has no default
number of kernels; the adapter uses 25, the classical ``dmp``'s.

The adapter imitates the demo (``imitate_path``, which resamples it over the
canonical run time 1 at the library's default ``dt = 0.01``), then executes
with ``tau = 1 / T`` for a commanded duration ``T`` (pydmps: "increase tau to
make the system execute faster") and the control period as the library's
``dt`` at each step.  A goal change between steps sets ``goal``, which the
library's next step reads (attractor and scaling).  pydmps' ``ddy`` is in
its time units: ``State.ddy = tau * ddy``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..interface import FIXED_DURATION, Changes, Demo, FloatArray, State, Variant, per_instance
from . import library_version

#: Kernels per DoF: pydmps has no default; the classical ``dmp``'s number.
N_BFS = 25


class PyDMPsDMP(Variant):
    """pydmps ``DMPs_discrete`` behind the variant interface.

    Parameters
    ----------
    n_bfs : int
        Kernels per DoF (25; pydmps requires it).
    phase_stopping : float
        Gain ``a_e`` [1/m^2]: a closed-loop step passes pydmps' ``step`` the
        ``error = a_e ||y_m - y||^2`` that its error coupling divides the canonical
        system and the dynamics by (docs/peers.md §2); 0 (default) ignores the
        measured state, > 0 declares ``measured_state``.
    """

    name = "pydmps_dmp"
    label = f"pydmps {library_version('pydmps')} DMPs_discrete"
    basis_parameter = "n_bfs"
    # pydmps' rollout() runs exactly run_time / tau: no convergence tail.
    stopping = FIXED_DURATION

    @per_instance(frozenset({"online_goal"}))
    def capabilities(self) -> frozenset[str]:
        """The declared capabilities, with ``measured_state`` when ``phase_stopping > 0``."""
        declared: frozenset[str] = type(self).capabilities
        return declared | {"measured_state"} if self._gain > 0.0 else declared

    def __init__(self, n_bfs: int = N_BFS, phase_stopping: float = 0.0) -> None:
        super().__init__()
        self.n_bfs = int(n_bfs)
        gain = float(phase_stopping)
        if not (math.isfinite(gain) and gain >= 0.0):
            raise ValueError(f"phase_stopping must be a finite gain >= 0, got {phase_stopping!r}")
        self.phase_stopping = phase_stopping
        self._gain = gain
        self._error = 0.0
        self._dmp: Any = None

    def _fit(self, demo: Demo) -> None:
        from pydmps.dmp_discrete import DMPs_discrete

        dmp = DMPs_discrete(n_dmps=demo.n_dof, n_bfs=self.n_bfs)
        # imitate_path takes (n_dmps, samples) and resamples it over the canonical run time
        dmp.imitate_path(y_des=np.array(demo.y.T, dtype=float))
        self._dmp = dmp
        self._library_dt = float(dmp.dt)

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        dmp = self._dmp
        dmp.y0 = y0.copy()
        dmp.goal = goal.copy()
        dmp.reset_state()
        self._tau = 1.0 / duration
        self._t = 0.0
        self._error = 0.0
        return State(0.0, 0.0, y0.copy(), np.zeros_like(y0), self._acceleration())

    def _acceleration(self) -> FloatArray:
        """The library's acceleration at the current state, in seconds."""
        dmp, tau = self._dmp, self._tau
        x = dmp.cs.x
        psi = dmp.gen_psi(x)
        f = x * (dmp.goal - dmp.y0) * (dmp.w @ psi) / np.sum(psi)
        ddy = (dmp.ay * (dmp.by * (dmp.goal - dmp.y) - dmp.dy / tau) + f) * tau
        return np.asarray(tau * ddy, dtype=float)

    def _measure(self, y: FloatArray, dy: FloatArray | None) -> None:
        """pydmps' error coupling of the next step: ``a_e ||y_m - y||^2``."""
        self._error = self._gain * float(np.sum((y - np.asarray(self._dmp.y, dtype=float)) ** 2))

    def _step(self, dt: float, changes: Changes) -> State:
        dmp = self._dmp
        if changes.goal is not None:
            dmp.goal = changes.goal.copy()
        dmp.dt = dmp.cs.dt = dt
        error, self._error = self._error, 0.0
        y, dy, _ = dmp.step(tau=self._tau, error=error) if error else dmp.step(tau=self._tau)
        self._t += dt
        return State(
            self._t,
            self._t / self._duration,
            np.array(y, dtype=float),
            np.array(dy, dtype=float),
            self._acceleration(),
        )
