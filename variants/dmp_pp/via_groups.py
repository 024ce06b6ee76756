"""DMP++'s via-point groups: the constraints of one named group (docs/method.md §5.10, §5.13)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..core.inputs import FloatArray
from ..core.kernels import GaussianBasis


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
        The points' positions in the group as it was set (constraint keys).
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
