"""``mp_promp``: movement_primitives' ``ProMP`` learned from one demo, adapted by conditioning.

A ProMP is a distribution over trajectories ``y(s) = Phi(s)^T w``,
``w ~ N(mu_w, Sigma_w)``, on the normalised time ``s = t / T`` (10 normalised
Gaussians per DoF, the library's default).  ``ProMP.imitate`` learns
``(mu_w, Sigma_w)`` by EM with the prior its docstring documents (``P = I``,
``mu_0 = 0``, ``k_0 = nu_0 = 0``, ``Sigma_0 = 0``, ``alpha_0 = beta_0 = 0``, Lazaric &
Ghavamzadeh 2010); from **one** demonstration ``Sigma_w`` is the posterior
covariance of that demo's weights under the library's observation model
(small, but full rank), so conditioning works: exact conditioning on a
position at a phase (``condition_position``, Paraschos et al. 2013 eqs. (5)-(6),
zero observation covariance, the library's default; several points through
``movement_primitives.promp.via_points``) moves the mean trajectory through
it, the deformation shaped by ``Sigma_w`` (docs/peers.md §4).

Execution: the start ``y0`` (``s = 0``) and the goal (``s = 1``) are
conditioned at ``start``; a goal or via-point change re-conditions the
learned ProMP on the **current position** at the current phase (so the path
stays continuous), the goal at ``s = 1`` and the active via-points still
ahead.  Via-points without phases get the phase of the closest point of the
mean path in force (in traversal order, after the current phase).
``State.y`` is the mean trajectory at ``s``, ``dy`` the library's mean
velocity ``/ T``, ``ddy`` its central difference in ``s`` (the library gives
no accelerations).  A ProMP is not a dynamical system: it ends exactly at
``t = T`` on the goal.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..interface import FIXED_DURATION, Changes, Demo, FloatArray, State, Variant
from . import library_version

#: The library's default number of weights per dimension (``ProMP(n_weights_per_dim=10)``).
LIBRARY_N_WEIGHTS = 10
#: Phase step of the central difference giving the acceleration.
_H = 1e-4
#: Samples of the mean path searched for a via-point's phase.
_SEARCH = 401


class MPProMP(Variant):
    """movement_primitives ``ProMP`` behind the variant interface.

    Parameters
    ----------
    n_weights_per_dim : int
        Kernels per DoF (the library's default, 10, unless a scenario fixes it).

    Attributes
    ----------
    via_point_phases : dict of str to numpy.ndarray
        The phases the active via-point groups are conditioned at.
    """

    name = "mp_promp"
    label = f"movement_primitives {library_version('movement-primitives')} ProMP"
    basis_parameter = "n_weights_per_dim"
    capabilities = frozenset({"online_goal", "via_points"})
    stopping = FIXED_DURATION

    def __init__(self, n_weights_per_dim: int = LIBRARY_N_WEIGHTS) -> None:
        super().__init__()
        self.n_weights_per_dim = int(n_weights_per_dim)
        self._learned: Any = None
        self._promp: Any = None
        self.via_point_phases: dict[str, FloatArray] = {}

    def _fit(self, demo: Demo) -> None:
        from movement_primitives.promp import ProMP

        s = (demo.t - demo.t[0]) / demo.duration
        promp = ProMP(n_dims=demo.n_dof, n_weights_per_dim=self.n_weights_per_dim)
        promp.imitate([s], [np.array(demo.y, dtype=float)])
        self._learned = promp

    # ------------------------------------------------------------ conditioning
    def _condition(self, s_now: float, y_now: FloatArray) -> None:
        """Condition the learned ProMP on ``y_now`` at ``s_now``, the goal and the via-points."""
        from movement_primitives.promp import via_points

        assert self._goal_now is not None
        ts = [s_now, 1.0]
        ys = [y_now, self._goal_now]
        for name in sorted(self._points):
            for s, p in zip(self.via_point_phases[name], self._points[name], strict=True):
                if s_now < s < 1.0:
                    ts.append(float(s))
                    ys.append(p)
        order = np.argsort(ts, kind="stable")
        self._promp = via_points(
            self._learned, np.asarray(ts)[order], np.asarray(ys, dtype=float)[order]
        )

    def _search_phases(self, points: FloatArray, s_from: float) -> FloatArray:
        """Phases of the closest points of the mean path in force, in traversal order."""
        grid = np.linspace(s_from, 1.0, _SEARCH)
        path = _query(self._promp.mean_trajectory, grid)
        out = np.empty(len(points))
        lo = 0
        for i, p in enumerate(points):
            k = lo + int(np.argmin(np.linalg.norm(path[lo:] - p, axis=1)))
            out[i], lo = grid[k], k
        return out

    # ---------------------------------------------------------------- hooks
    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._t = 0.0
        self._goal_now: FloatArray | None = goal.copy()
        self._points: dict[str, FloatArray] = {}
        self.via_point_phases = {}
        self._condition(0.0, y0)
        return self._make_state()

    def _make_state(self) -> State:
        T = self._duration
        s = min(self._t / T, 1.0)
        lo, hi = max(s - _H, 0.0), min(s + _H, 1.0)
        y = _query(self._promp.mean_trajectory, [s])[0]
        v = _query(self._promp.mean_velocities, [lo, s, hi])
        ddy = (v[2] - v[0]) / (hi - lo) / T**2
        return State(self._t, s, y, v[1] / T, ddy)

    def _step(self, dt: float, changes: Changes) -> State:
        if changes:
            s_now = min(self._t / self._duration, 1.0)
            y_now = _query(self._promp.mean_trajectory, [s_now])[0]
            if changes.goal is not None:
                self._goal_now = changes.goal.copy()
            for name in changes.removed:
                self._points.pop(name, None)
                self.via_point_phases.pop(name, None)
            for name, (pts, ph) in changes.added.items():
                self._points[name] = pts
                self.via_point_phases[name] = (
                    self._search_phases(pts, s_now) if ph is None else np.asarray(ph, dtype=float)
                )
            self._condition(s_now, y_now)
        self._t += dt
        return self._make_state()


def _query(fn: Callable[[FloatArray], Any], phases: Sequence[float] | FloatArray) -> FloatArray:
    """``fn`` (``mean_trajectory``, ``mean_velocities``) at ``phases`` in ``[0, 1]``.

    The library divides the times it is given by their maximum (in place), as if
    they were a whole sequence from 0 to the end: a fresh array ending at
    ``s = 1`` makes that division the identity, and its last row is dropped.
    """
    ts = np.append(np.asarray(phases, dtype=float), 1.0)
    return np.asarray(fn(ts), dtype=float)[:-1]


class MPProMPDefaults(MPProMP):
    """``mp_promp`` as the library ships it: ``ProMP`` with 10 weights per dimension.

    A labelled, unranked entry (:func:`dmpbench.variants.registry.is_ranked`): the
    scenarios do not hand it the grid's basis size, so it runs as the library ships.
    """

    name = "mp_promp@defaults"
    label = f"{MPProMP.label} (library defaults)"
