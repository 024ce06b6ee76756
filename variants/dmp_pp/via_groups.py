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
