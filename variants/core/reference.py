"""The time-domain reference of a phase-parametrised variant: one ``reference()`` for all."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np
from numpy.typing import ArrayLike

from ..interface import Variant
from .inputs import FloatArray
from .kernels import time_derivatives


class PhaseReferenceVariant(Variant):
    """A :class:`Variant` whose motion follows a reference ``y_s(s)`` it can evaluate anywhere.

    Subclasses implement :meth:`_phase_reference` (the reference and its
    phase derivatives with the current parameters); :meth:`reference` adds the
    validation, the default phase speed and the chain rule to time.
    """

    def reference(
        self, s: ArrayLike, sdot: float | None = None, sddot: float = 0.0
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reference ``(y_s, y_s', y_s'')`` in time at phase(s) ``s`` with the current parameters.

        Parameters
        ----------
        s : float or array_like
            Phase(s).
        sdot : float, optional
            Phase speed (default ``1/T_f``).
        sddot : float
            Phase acceleration.

        Returns
        -------
        tuple of numpy.ndarray
            Position, velocity and acceleration, ``(n,)`` each for a scalar
            ``s``, ``(M, n)`` for ``M`` phases:
            ``y' = y_s,s sdot``, ``y'' = y_s,ss sdot^2 + y_s,s sddot``.
        """
        self._require_started()
        sd = 1.0 / self._duration if sdot is None else float(sdot)
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        pos, ds, dds = self._phase_reference(s_arr)
        vel, acc = time_derivatives(ds, dds, sd, sddot)
        if np.ndim(s) == 0:
            return pos[0], vel[0], acc[0]
        return pos, vel, acc

    @abstractmethod
    def _phase_reference(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(y_s, dy_s/ds, d^2y_s/ds^2)`` at the phases ``s`` (M,), each (M, n)."""
