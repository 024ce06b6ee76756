"""DMP++'s constraint batches and their ledger (docs/method.md §5.7, §5.8; paper Theorem 2).

:class:`ConstraintSet` applies a batch of constraints ``(H, Z, r)`` to the weights by the
recursive update (:func:`dmpbench.variants.core.rls.rls_update`), builds the init batch
of the endpoints, and with ``record_constraints=True`` keeps the net set of active
constraints for the check against the one-batch solution.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.rls import rls_update
from ..interface import FloatArray
from .cycle_arrays import CycleArrays

__all__ = ["ConstraintSet"]


class ConstraintSet(CycleArrays):
    """Constraint batches applied to ``(W, P)``, and the ledger of the active ones."""

    def _endpoint_batch(
        self, yw: FloatArray, vw: FloatArray, aw: FloatArray, gw: FloatArray, sd: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, list[Any]]:
        """The init batch (docs/method.md §5.8): ``(yw, vw, aw)`` at s = 0, ``(gw, 0, 0)`` at 1.

        Values in weight space; velocities and accelerations in time units at the
        phase speed ``sd`` (with ``sddot = 0``, as at the start of a motion).
        """
        H = np.column_stack(
            [
                self._phi0,
                self._dphi0 * sd,
                self._ddphi0 * sd * sd,
                self._dphi1 * sd,
                self._ddphi1 * sd * sd,
                self._phi1,
            ]
        )
        zeros = np.zeros_like(gw)
        Z = np.vstack([yw, vw, aw, zeros, zeros, gw])
        ti, tf = self.tol.initial, self.tol.final
        r = np.array([ti[0], ti[1], ti[2], tf[1], tf[2], tf[0]])
        return H, Z, r, ["init_p", "init_v", "init_a", "final_v", "final_a", "final_p"]

    def _apply(
        self, H: FloatArray, Z: FloatArray, r: FloatArray, keys: list[Any] | None = None
    ) -> None:
        rls_update(self.W, self.P, H, Z, r)
        self._acc_valid = False
        if keys is not None:
            self._record(H, Z, r, keys)

    def _record(self, H: FloatArray, Z: FloatArray, r: FloatArray, keys: list[Any]) -> None:
        """Keep the net constraint set (``record_constraints=True``)."""
        if self._ledger is not None:
            for j, key in enumerate(keys):
                if r[j] > 0:
                    self._ledger[key] = (H[:, j].copy(), Z[j].copy(), float(r[j]))
                else:
                    self._ledger.pop(key, None)

    @property
    def constraint_prior(self) -> tuple[FloatArray, FloatArray]:
        """``(W, P)`` the active constraints are applied to: ``(W_0, P_0)`` at :meth:`start`.

        After a re-timed late goal move (docs/method.md §5.13) the prior weights are those
        of the remainder, ``W_r``, with ``P_0``.
        """
        self._require_started()
        return self._W_prior.copy(), self.P0_.copy()

    def active_constraints(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The net set of active constraints ``(H (N, m), Z (m, n), r (m,))``.

        Needs ``record_constraints=True``.  Applying them in one batch to
        :attr:`constraint_prior` (:func:`dmpbench.variants.core.rls.batch_solution`) gives the
        current weights (paper Theorem 2).
        """
        if self._ledger is None:
            raise RuntimeError(
                "construct DMPPlusPlus(record_constraints=True) to record constraints"
            )
        items = list(self._ledger.values())
        H = np.column_stack([h for h, _, _ in items])
        Z = np.vstack([z for _, z, _ in items])
        r = np.array([e for _, _, e in items])
        return H, Z, r
