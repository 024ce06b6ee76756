"""DMP++'s via-point groups: the constraints of one named group (docs/method.md §5.10, §5.13).

Also the placement rule of searched phases (docs/method.md §5.10, "Via-points the remaining
path cannot meet"): :func:`inside_search` keeps the points whose nearest-point search found a
phase strictly inside its interval, and :data:`VIA_ACCELERATION_LIMIT` bounds the reference's
peak acceleration a group may cause.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..compiled.via_cycle import GROUP
from ..core.inputs import FloatArray
from ..core.kernels import GaussianBasis
from ..hooks import VariantWarning

#: Largest peak acceleration of the reference over the rest of the motion that a group with
#: searched phases may cause, in multiples of the reference's own peak at ``start``
#: (``a_ref``, docs/method.md §5.13).  The paper's own groups reach 2.66 (Figs. 3-4), 5.76
#: (the pose suite's tall box with its obstacle) and at most 1.29 on LASA; random groups
#: that would fling the robot reach 8-85 (docs/method.md §5.10).
VIA_ACCELERATION_LIMIT = 8.0


class ViaPointsLeftOut(VariantWarning):
    """Via-points a DMP++ execution cannot meet without a jump were left out (§5.10)."""


def inside_search(phases: FloatArray, s_now: float) -> npt.NDArray[np.bool_]:
    """Which searched phases lie strictly inside their search interval (docs/method.md §5.10).

    The backward search gives point ``l`` the nearest phase in ``[s_now, s_{l+1}]``
    (``s_{L+1} = 1``).  A result at either end means that no point of the remaining path
    is nearer than the interval's end: the via-point lies behind the robot
    (``s_l = s_now``: a second position constraint at the current state's phase), beyond
    the goal (``s_L = 1``: at the final position's phase) or out of order in its group
    (``s_l = s_{l+1}``: two positions on one phase).  Such a point cannot be met without a
    jump of the reference.

    Parameters
    ----------
    phases : numpy.ndarray, shape (L,)
        Phases from :func:`~dmpbench.variants.core.phase_search.search_phases` (backward).
    s_now : float
        The phase the search started from (clamped to [0, 1]).

    Returns
    -------
    numpy.ndarray of bool, shape (L,)
        True for the points that can be added.
    """
    upper = np.append(phases[1:], 1.0)
    lower = min(max(s_now, 0.0), 1.0)
    return np.asarray((phases > lower) & (phases < upper))


@dataclass
class ViaPointGroup:
    """The active position constraints of one via-point group, as added to the weights.

    Removing the group applies exactly these regressors and values with ``-r``
    (Theorem 5), so they are kept as added.

    Attributes
    ----------
    phases : numpy.ndarray, shape (L,)
        Assigned phases.
    H : numpy.ndarray, shape (N, L)
        Position regressors ``phi(s_l)``.
    Z : numpy.ndarray, shape (L, n)
        Values in weight space.
    r : numpy.ndarray, shape (L,)
        ε of each point.
    index : numpy.ndarray, shape (L,)
        The points' positions in the group as it was set (constraint keys); points refused
        by the placement rule (docs/method.md §5.10) or passed before a re-timing are absent.
    """

    phases: FloatArray
    H: FloatArray
    Z: FloatArray
    r: FloatArray
    index: npt.NDArray[np.intp]

    def future(self, s_now: float, stretch: float | None, basis: GaussianBasis) -> ViaPointGroup:
        """The points not yet passed, at phases mapped onto a re-timed remainder (§5.13).

        ``sigma = (s - s_now) * stretch`` for the points with ``s > s_now``; with
        ``stretch=None`` (re-timed after the end) no point is left.
        """
        if stretch is None:
            keep = np.zeros(self.r.size, dtype=bool)
            stretch = 0.0
        else:
            keep = self.phases > s_now
        sigma = (self.phases[keep] - s_now) * stretch
        return ViaPointGroup(
            sigma, basis.values(sigma).T.copy(), self.Z[keep], self.r[keep], self.index[keep]
        )


class PackedGroup:
    """A via-point group placed by the compiled event cycle, kept in its packed vector.

    :func:`~dmpbench.variants.compiled.via_cycle.via_event_cycle` writes the group's
    phases, regressors, values and ε into one vector and removes the group from it when it
    is replaced; this class gives them as :class:`ViaPointGroup`'s attributes (views of the
    vector, made on access).

    Parameters
    ----------
    packed : numpy.ndarray
        The packed vector (:func:`~dmpbench.variants.compiled.via_cycle.packed_group_size`
        entries, its header written by the compiled cycle).
    """

    __slots__ = ("packed",)

    def __init__(self, packed: FloatArray) -> None:
        self.packed = packed

    def _header(self) -> tuple[int, int, list[int]]:
        """``L``, ``k`` and the sections' first entries (header order)."""
        h = [int(x) for x in self.packed[: len(GROUP)].tolist()]
        return h[GROUP.points], h[GROUP.placed], h

    def _dims(self) -> tuple[int, int, int, list[int]]:
        """``k``, ``n``, ``N`` and the sections' first entries."""
        L, k, h = self._header()
        n = (h[GROUP.z] - h[GROUP.zw]) // L
        N = (self.packed.shape[0] - h[GROUP.h]) // L
        return k, n, N, h

    @property
    def searched_phases(self) -> FloatArray:
        """The phases the search found for every point (L,)."""
        L, _, h = self._header()
        return self.packed[h[GROUP.phases] : h[GROUP.phases] + L]

    @property
    def searched_points(self) -> FloatArray:
        """Every point in weight space (L, n)."""
        L, _, h = self._header()
        n = (h[GROUP.z] - h[GROUP.zw]) // L
        return self.packed[h[GROUP.zw] : h[GROUP.z]].reshape(L, n)

    @property
    def phases(self) -> FloatArray:
        """Assigned phases of the points in use (k,)."""
        _, k, h = self._header()
        return self.packed[h[GROUP.placed_phases] : h[GROUP.placed_phases] + k]

    @property
    def H(self) -> FloatArray:
        """Position regressors ``phi(s_l)`` (N, k)."""
        k, _, N, h = self._dims()
        return self.packed[h[GROUP.h] : h[GROUP.h] + N * k].reshape(N, k)

    @property
    def Z(self) -> FloatArray:
        """Values in weight space (k, n)."""
        k, n, _, h = self._dims()
        return self.packed[h[GROUP.z] : h[GROUP.z] + k * n].reshape(k, n)

    @property
    def r(self) -> FloatArray:
        """ε of each point in use (k,)."""
        _, k, h = self._header()
        return self.packed[h[GROUP.r] : h[GROUP.r] + k]

    @property
    def index(self) -> npt.NDArray[np.intp]:
        """The points' positions in the group as it was set (k,)."""
        L, k, h = self._header()
        if k == 0:  # none inside, or the group refused whole
            return np.zeros(0, dtype=np.intp)
        return np.flatnonzero(self.packed[h[GROUP.inside] : h[GROUP.inside] + L])

    def unpacked(self) -> ViaPointGroup:
        """The same group as a :class:`ViaPointGroup` (copies of its arrays)."""
        return ViaPointGroup(
            self.phases.copy(), self.H.copy(), self.Z.copy(), self.r.copy(), self.index
        )

    def future(self, s_now: float, stretch: float | None, basis: GaussianBasis) -> ViaPointGroup:
        """:meth:`ViaPointGroup.future` of the same group."""
        return self.unpacked().future(s_now, stretch, basis)
