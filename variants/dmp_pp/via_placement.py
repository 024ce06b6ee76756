"""DMP++'s via-point groups: placement, addition and removal (docs/method.md §5.10).

A group given without phases gets them by the backward phase search against the
current reference; the points the remaining path cannot meet without a jump are left
out (:class:`~.via_groups.ViaPointsLeftOut`).  A group is added as one constraint batch
and removed by its downdate.  Called only on via-point events, which run as a few compiled
calls (:mod:`dmpbench.variants.compiled.via_event`, docs/performance.md §4.2).
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt

from ..compiled.dmp_pp_cycle import KERN
from ..compiled.via_event import (
    REFUSED,
    UNDECIDED,
    add_searched_group,
    remove_group,
)
from ..core.canonical import CanonicalSystem
from ..core.rls import rls_update
from ..interface import FloatArray
from .constraints import ConstraintSet
from .late_goal import peak_acceleration
from .via_groups import VIA_ACCELERATION_LIMIT, ViaPointGroup, ViaPointsLeftOut, inside_search

__all__ = ["ViaPointPlacement"]


def singular_error(info: int) -> np.linalg.LinAlgError:
    """The error of a singular innovation matrix (``info`` of the solve, > 0)."""
    return np.linalg.LinAlgError(f"singular innovation matrix S in the RLS update (info={info})")


def _raise_singular(info: int) -> None:
    if info != 0:
        raise singular_error(info)


def warn_left_out(name: str, n_points: int, index: npt.NDArray[np.intp], stacklevel: int) -> None:
    """Warn that the points of group ``name`` not in ``index`` were left out (§5.10).

    The warning names the frame ``stacklevel`` frames up from this function (1: its
    caller).
    """
    left = sorted(set(range(n_points)) - set(index.tolist()))
    warnings.warn(
        f"dmp_pp: via-point group {name!r}: points {left} left out, the "
        "remaining path cannot meet them without a jump (docs/method.md §5.10); "
        "via_point_indices lists the points in use",
        ViaPointsLeftOut,
        stacklevel=stacklevel + 1,
    )


class ViaPointPlacement(ConstraintSet):
    """The via-point events of DMP++ and the phases and points of the active groups."""

    def _add_group(self, name: str, points: FloatArray, phases: FloatArray | None) -> None:
        zw = self._to_weight_space(points)
        if phases is None:
            # Backward search (docs/method.md §5.10, [M]) in task space: with
            # y_s = y0 + K_s (W^T phi - yhat_d0) and zw = K_s^-1 (y_v - y0) + yhat_d0 the
            # distance is ||K_s (W^T phi(s_k) - zw)|| (a weight-space one would differ for
            # a non-orthogonal K_s such as the classical diagonal one).
            searched, index, H = self._search_and_place(zw)
            # warnings name Variant.step, 3 frames up from here: _step, _checked_step, step
            self._groups[name] = self._searched_group(name, searched, index, H, zw, 4)
            return
        index = np.arange(points.shape[0])
        H = self.basis_.values(phases).T.copy()
        r = np.full(index.size, self.tol.via)
        if r.size:
            self._apply(H, zw, r, keys=[("via", name, j) for j in index])
        self._groups[name] = ViaPointGroup(phases.copy(), H, zw, r, index)

    def _searched_group(
        self,
        name: str,
        phases: FloatArray,
        index: npt.NDArray[np.intp],
        H: FloatArray,
        zw: FloatArray,
        stacklevel: int,
    ) -> ViaPointGroup:
        """The group of the placed points ``index`` (already applied to ``W`` and ``P``).

        Warns of the points left out, naming the frame ``stacklevel`` frames up from this
        method (1: its caller), the line of :meth:`Variant.step` that ran the event.
        """
        L = zw.shape[0]
        if index.size < L:
            warn_left_out(name, L, index, stacklevel + 1)
            phases, zw = phases[index], zw[index]
        r = np.full(index.size, self.tol.via)
        if r.size:
            self._acc_valid = False
            if self._ledger is not None:
                self._record(H, zw, r, [("via", name, j) for j in index])
        return ViaPointGroup(phases, H, zw, r, index)

    def _search_and_place(
        self, zw: FloatArray
    ) -> tuple[FloatArray, npt.NDArray[np.intp], FloatArray]:
        """Phases, the placed points and their regressors (N, k) of a group without phases.

        The backward search, the placement rule and the group's batch in one compiled call
        (:func:`~dmpbench.variants.compiled.via_event.add_searched_group`): ``W`` and ``P``
        are updated when the group is placed.  A peak acceleration too near the limit for
        the compiled sum to decide is decided by :meth:`_placeable`, as before.
        """
        L = zw.shape[0]
        N = self.basis_.n_kernels
        ph = self._phase
        table, scratch = self._event_arrays(zw.shape[1])
        phases, inside, H = np.empty(L), np.empty(L), np.empty(N * L)
        status = add_searched_group(
            self.W,
            self.P,
            self._kern[KERN.centers],
            self._cfg,
            self._KsT,
            zw,
            table,
            scratch,
            phases,
            inside,
            H,
            ph.s,
            int(self.basis_.truncate is None),
            self.tol.via,
            ph.sdot_d if isinstance(ph, CanonicalSystem) else ph.sdot,
            VIA_ACCELERATION_LIMIT * self._a_ref,
        )
        if status > 0:
            index = np.arange(L) if status == L else np.flatnonzero(inside)
            return phases, index, H[: N * status].reshape(N, status)
        if status == UNDECIDED:
            return (phases, *self._place_near_limit(phases, zw))
        if status < REFUSED:  # a singular innovation matrix
            _raise_singular(-status - 2)
        return phases, np.zeros(0, dtype=np.intp), np.empty((N, 0))

    def _place_near_limit(
        self, phases: FloatArray, zw: FloatArray
    ) -> tuple[npt.NDArray[np.intp], FloatArray]:
        """The placed points and their regressors when the compiled verdict was left open.

        :meth:`_placeable` decides; the points it keeps are added as one batch.
        """
        index = self._placeable(phases, zw)
        H = self.basis_.values(phases[index]).T.copy()
        if index.size:
            self._apply(H, zw[index], np.full(index.size, self.tol.via))
        return index, H

    def _event_arrays(self, n: int) -> tuple[FloatArray, FloatArray]:
        """``phi''`` on the prior grid with the grid's phases (N + 1, G), and search scratch.

        Made on the first event after a fit (the grid) or a change of ``n`` (the scratch).
        """
        grid = self._ddphi_grid
        rows = grid.shape[1] + 2 * n + 1  # phi (N), the search's differences (2 n + 1)
        arrays = self._event_scratch
        if arrays is None or arrays[0] is not grid or arrays[2].shape[0] != rows:
            table = np.ascontiguousarray(np.vstack([grid.T, self._grid[None, :]]))
            scratch = np.empty((rows, self.n_search))
            arrays = self._event_scratch = (grid, table, scratch)
        return arrays[1], arrays[2]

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
            _raise_singular(remove_group(self.W, self.P, g.H, g.Z, g.r))
            self._acc_valid = False
            if self._ledger is not None:
                self._record(g.H, g.Z, -g.r, [("via", name, j) for j in g.index])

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
