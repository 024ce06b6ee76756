"""DMP++'s via-point groups: placement, addition and removal (docs/method.md §5.10).

A group given without phases gets them by the backward phase search against the
current reference; the points the remaining path cannot meet without a jump are left
out (:class:`~.via_groups.ViaPointsLeftOut`).  A group is added as one constraint batch
and removed by its downdate.  Called only on via-point events.
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt

from ..core.canonical import CanonicalSystem
from ..core.phase_search import GMPPath, search_phases
from ..core.rls import rls_update
from ..interface import FloatArray
from .constraints import ConstraintSet
from .late_goal import peak_acceleration
from .via_groups import VIA_ACCELERATION_LIMIT, ViaPointGroup, ViaPointsLeftOut, inside_search

__all__ = ["ViaPointPlacement"]


class ViaPointPlacement(ConstraintSet):
    """The via-point events of DMP++ and the phases and points of the active groups."""

    def _add_group(self, name: str, points: FloatArray, phases: FloatArray | None) -> None:
        zw = self._to_weight_space(points)
        if phases is None:
            # Backward search (docs/method.md §5.10, [M]) in task space: with
            # y_s = y0 + K_s (W^T phi - yhat_d0) and zw = K_s^-1 (y_v - y0) + yhat_d0 the
            # distance is ||K_s (W^T phi(s_k) - zw)|| (a weight-space one would differ for
            # a non-orthogonal K_s such as the classical diagonal one).
            path = GMPPath(self.basis_, self.W, metric=self._scaling_T())
            phases = search_phases(path, zw, self._phase.s, self.n_search, backward=True)
            index = self._placeable(phases, zw)
            if index.size < points.shape[0]:
                left = sorted(set(range(points.shape[0])) - set(index.tolist()))
                warnings.warn(
                    f"dmp_pp: via-point group {name!r}: points {left} left out, the "
                    "remaining path cannot meet them without a jump (docs/method.md §5.10); "
                    "via_point_indices lists the points in use",
                    ViaPointsLeftOut,
                    stacklevel=4,
                )
            phases, zw = phases[index], zw[index]
        else:
            index = np.arange(points.shape[0])
        H = self.basis_.values(phases).T.copy()
        r = np.full(index.size, self.tol.via)
        if r.size:
            self._apply(H, zw, r, keys=[("via", name, j) for j in index])
        self._groups[name] = ViaPointGroup(phases.copy(), H, zw, r, index)

    def _placeable(self, phases: FloatArray, zw: FloatArray) -> npt.NDArray[np.intp]:
        """The searched points that can be met without a jump (docs/method.md §5.10).

        Points whose search ended at its interval's end are left out
        (:func:`~.via_groups.inside_search`); the group is refused whole if the others
        would raise the reference's peak acceleration over the rest of the motion above
        ``VIA_ACCELERATION_LIMIT a_ref`` (predicted on copies of ``W`` and ``P``).
        """
        keep = np.flatnonzero(inside_search(phases, self._phase.s))
        if keep.size == 0:
            return keep
        W, P = self.W.copy(), self.P.copy()
        H = self.basis_.values(phases[keep]).T.copy()
        rls_update(W, P, H, zw[keep], np.full(keep.size, self.tol.via))
        ph = self._phase
        sd = ph.sdot_d if isinstance(ph, CanonicalSystem) else ph.sdot
        rows = self._ddphi_grid[int(np.searchsorted(self._grid, ph.s)) :]
        peak = peak_acceleration(rows, W, self._scaling_T()) * sd * sd
        return keep if peak <= VIA_ACCELERATION_LIMIT * self._a_ref else keep[:0]

    def _remove_group(self, name: str) -> None:
        g = self._groups.pop(name)
        if g.r.size:  # a group whose points were all passed before a re-timing has none
            self._apply(g.H, g.Z, -g.r, keys=[("via", name, j) for j in g.index])

    @property
    def via_point_phases(self) -> dict[str, FloatArray]:
        """Assigned phases of the active via-point groups (of their points in use)."""
        return {k: g.phases.copy() for k, g in self._groups.items()}

    @property
    def via_point_indices(self) -> dict[str, npt.NDArray[np.intp]]:
        """Which points of each group are in use, as positions in the group as set.

        Points with searched phases that the remaining path cannot meet are left out
        (docs/method.md §5.10), and so are points passed before a re-timing (§5.13);
        :attr:`via_point_phases` lists the phases of these points, in this order.
        """
        return {k: g.index.copy() for k, g in self._groups.items()}
