"""``mp_dmp``: movement_primitives' ``DMP`` (Ijspeert et al. 2013 as that library implements it).

The library's transformation system, with its defaults (``alpha_y = 25``,
``beta_y = 6.25``, 10 weights per dimension, exponential phase
``z = exp(-alpha_z t / tau)`` with ``z(tau) = 0.01``, RK4 steps -- the Cython
ones when its extension is built)::

    tau^2 y'' = alpha_y (beta_y (g - y) - tau y') + f(z),   f(z) = z sum(psi w) / sum(psi)

The forcing term carries **no** spatial scaling ``(g - y0) / (g_d - y_d0)``:
the learned force is added unchanged for any start and goal.  So it neither
overscales, freezes nor mirrors on the paper's Fig. 1 cases, unlike the
classical ``dmp`` (docs/peers.md §3).

The adapter fits with ``DMP.imitate`` on the demo's samples (the library
differentiates them itself), sets ``execution_time_`` to the commanded
duration (its temporal scaling), ``dt_`` to each control period and calls
``DMP.step``; a goal change between steps is ``configure(goal_y=...)``, which
the library reads at its next step.  ``State.s`` is the normalised time
``t / T`` (as for every variant here); the acceleration is the library's
transformation system evaluated at the new state.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..interface import FIXED_DURATION, Changes, Demo, FloatArray, State, Variant, per_instance
from . import library_version

#: The library's default number of weights per dimension (``DMP(n_weights_per_dim=10)``).
LIBRARY_N_WEIGHTS = 10


class MPDMP(Variant):
    """movement_primitives ``DMP`` behind the variant interface.

    Parameters
    ----------
    n_weights_per_dim : int
        Kernels per DoF (the library's default, 10, unless a scenario fixes it).
    p_gain : float
        The library's tracking-error gain (``DMP(p_gain=...)``, default 0): its
        ``DMP.step(last_y, last_yd)`` couples the error between its own state and
        ``last_y``.  A closed-loop step passes the measured state as ``last_y``
        and ``last_yd``; with ``p_gain > 0`` the adapter declares ``measured_state``
        (docs/peers.md §2), with 0 the library ignores ``last_y`` and so does it.
    """

    name = "mp_dmp"
    label = f"movement_primitives {library_version('movement-primitives')} DMP"
    basis_parameter = "n_weights_per_dim"
    # The library's open_loop() runs exactly the execution time: no convergence tail.
    stopping = FIXED_DURATION

    @per_instance(frozenset({"online_goal"}))
    def capabilities(self) -> frozenset[str]:
        """The declared capabilities, with ``measured_state`` when ``p_gain > 0``."""
        declared: frozenset[str] = type(self).capabilities
        return declared | {"measured_state"} if float(self.p_gain) > 0.0 else declared

    def __init__(self, n_weights_per_dim: int = LIBRARY_N_WEIGHTS, p_gain: float = 0.0) -> None:
        super().__init__()
        self.n_weights_per_dim = int(n_weights_per_dim)
        gain = float(p_gain)
        if not (math.isfinite(gain) and gain >= 0.0):
            raise ValueError(f"p_gain must be a finite gain >= 0, got {p_gain!r}")
        self.p_gain = p_gain
        self._dmp: Any = None
        self._last: tuple[FloatArray, FloatArray] | None = None

    def _fit(self, demo: Demo) -> None:
        from movement_primitives.dmp import DMP

        T = demo.t - demo.t[0]
        dmp = DMP(
            n_dims=demo.n_dof,
            execution_time=float(T[-1]),
            n_weights_per_dim=self.n_weights_per_dim,
            p_gain=float(self.p_gain),
        )
        dmp.imitate(T, np.array(demo.y, dtype=float))
        self._dmp = dmp

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        dmp = self._dmp
        # execution_time_ rebuilds the forcing term for the new tau with the learned weights.
        dmp.execution_time_ = duration
        dmp.configure(t=0.0, start_y=y0.copy(), goal_y=goal.copy())
        dmp.reset()
        self._y, self._dy = y0.copy(), np.zeros_like(y0)
        self._last = None
        return State(0.0, 0.0, y0.copy(), self._dy.copy(), self._acceleration(0.0))

    def _acceleration(self, t: float) -> FloatArray:
        """The library's transformation system (its documented equation) at ``t``."""
        dmp = self._dmp
        tau = dmp.execution_time_
        f = np.asarray(dmp.forcing_term(t), dtype=float).reshape(-1)
        acc = dmp.alpha_y * (dmp.beta_y * (dmp.goal_y - self._y) - tau * self._dy) + f
        return np.asarray(acc / tau**2, dtype=float)

    def _measure(self, y: FloatArray, dy: FloatArray | None) -> None:
        """The next ``DMP.step`` gets the measured state as ``last_y, last_yd``."""
        self._last = (y.copy(), self._dy.copy() if dy is None else dy.copy())

    def _step(self, dt: float, changes: Changes) -> State:
        dmp = self._dmp
        if changes.goal is not None:
            dmp.configure(goal_y=changes.goal.copy())
        dmp.dt_ = dt
        last, self._last = self._last, None
        y, dy = dmp.step(self._y, self._dy) if last is None else dmp.step(*last)
        self._y, self._dy = np.asarray(y, dtype=float), np.asarray(dy, dtype=float)
        t = float(dmp.t)
        return State(t, t / dmp.execution_time_, self._y.copy(), self._dy.copy(),
                     self._acceleration(t))  # fmt: skip


class MPDMPDefaults(MPDMP):
    """``mp_dmp`` as the library ships it: ``DMP`` with 10 weights per dimension.

    A labelled, unranked entry (:func:`dmpbench.variants.registry.is_ranked`): the
    scenarios do not hand it the grid's basis size, so it runs as the library ships.
    """

    name = "mp_dmp@defaults"
    label = f"{MPDMP.label} (library defaults)"
