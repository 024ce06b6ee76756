"""The state DMP++'s compiled cycle and its events share (docs/method.md §5.9, §5.11).

:class:`CycleArrays` declares the attributes of one execution, packs the arrays the
compiled cycle (``compiled/dmp_pp_cycle.py``) reads and writes, and maps positions
between task space and weight space (``z <- K_s^-1 (z - y_0) + yhat_d0``).  The
other parts of :class:`~dmpbench.variants.dmp_pp.primitive.DMPPlusPlus` build on it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from ..compiled.dmp_pp_cycle import (
    CFG,
    CFG_SIZE,
    KERN,
    VEC,
    acceleration,
    kernel_rows,
    remember_phase,
)
from ..core.canonical import CanonicalSystem, LinearPhase
from ..core.gmp import GMP
from ..core.kernels import GaussianBasis
from ..core.reference import PhaseReferenceVariant
from ..interface import FloatArray
from .cycle_pool import CyclePool
from .tolerances import Tolerances
from .via_groups import PackedGroup, ViaPointGroup

__all__ = ["CycleArrays"]


class CycleArrays(PhaseReferenceVariant):
    """The per-execution state of DMP++ and the packed arrays of its compiled cycle."""

    # set by __init__ and fit
    K: float
    D: float
    d2: float
    tol: Tolerances
    n_search: int
    prior_grid: int
    execution: str
    adapt_to_state: bool
    late_goal: str
    late_goal_tol: float
    _canonical_gains: tuple[float, float, float]
    _h_max: float
    gmp_: GMP
    basis_: GaussianBasis
    W0_: FloatArray
    P0_: FloatArray
    yd0_: FloatArray
    _phi0: FloatArray
    _dphi0: FloatArray
    _ddphi0: FloatArray
    _phi1: FloatArray
    _dphi1: FloatArray
    _ddphi1: FloatArray
    _grid: FloatArray
    _ddphi_grid: FloatArray
    #: The via-point events' kernel table and search scratch (made on the first event after
    #: a fit: ``(the grid they were made for, table, scratch)``).
    _event_scratch: tuple[FloatArray, FloatArray, FloatArray] | None
    # set by start, changed by the events
    W: FloatArray
    P: FloatArray
    _W_prior: FloatArray
    _W_whole: FloatArray | None
    _KsT: FloatArray
    _KsinvT: npt.NDArray[np.floating[Any]]  # from np.linalg.inv
    _identity_scaling: bool
    _offset: FloatArray
    _vec: FloatArray
    _kern: FloatArray
    _H: FloatArray
    _pool: CyclePool
    _r_state: FloatArray
    _cfg: FloatArray
    _acc_valid: bool
    _groups: dict[str, ViaPointGroup | PackedGroup]
    _ledger: dict[Any, tuple[FloatArray, FloatArray, float]] | None
    _n_state: int
    _reversing: bool
    _measured: tuple[FloatArray, FloatArray] | None
    _phase: CanonicalSystem | LinearPhase
    _a_ref: float
    _retimed: bool

    def _start_arrays(self, y0: FloatArray) -> None:
        """The packed arrays of the compiled cycle (compiled/dmp_pp_cycle.py) for one execution."""
        n, N = y0.shape[0], self.basis_.n_kernels
        ks = len(VEC)  # K_s^T, then K_s^-T: the last 2 n rows of vec
        self._vec = np.zeros((ks + 2 * n, n))
        self._vec[VEC.y] = y0
        self._vec[VEC.y0] = y0
        self._vec[VEC.yd0] = self.yd0_
        self._vec[VEC.k_offset] = self.K * self._offset
        self._vec[ks : ks + n] = self._KsT
        self._vec[ks + n :] = self._KsinvT
        basis = self.basis_
        centers, h, eps, trunc = basis.params
        # the fields, then the acceleration rows (set by _set_acceleration_rows)
        self._kern = np.zeros((len(KERN) + self.prior_grid + 1, N))
        self._kern[KERN.phi1] = self._phi1
        self._kern[KERN.centers] = centers
        self._H = np.empty((N, 3))
        self._pool = CyclePool(n)
        self._r_state = np.array(self.tol.state)
        eps_p, eps_v, eps_a = self.tol.state
        # the fields, the state update's 3 x 3 scratch, then the acceleration rows' norms
        self._cfg = np.zeros(CFG_SIZE + self.prior_grid + 1)
        self._cfg[: len(CFG)] = CFG.pack(
            k=self.K,
            d=self.D,
            eps_p=eps_p,
            eps_v=eps_v,
            eps_a=eps_a,
            eps_f=self.tol.final[0],
            tol=self.late_goal_tol,
            a_ref=0.0,  # set by start (the reference's own peak acceleration)
            h_max=self._h_max,
            identity=self._identity_scaling,
            retime=self.late_goal == "retime",
            grid=self.prior_grid,
            h=h,
            neps=eps,
            trunc=trunc,
            smin=basis.s_min,
            smax=basis.s_max,
            t=0.0,
            s_prev=0.0,
            sdot_prev=0.0,
        )
        self._acc_valid = False

    # Rows of the packed arrays, as views made on each access (a view kept as an attribute
    # would be copied apart from its array by copy.deepcopy or pickle).
    @property
    def _y(self) -> FloatArray:
        return self._vec[VEC.y]

    @property
    def _dy(self) -> FloatArray:
        return self._vec[VEC.dy]

    @property
    def _acc_row(self) -> FloatArray:
        return self._vec[VEC.acc]

    @property
    def _cur(self) -> FloatArray:
        """``[phi; phi'; phi'']`` at the current phase (rows of ``_kern``)."""
        return self._kern[KERN.phi : KERN.ddphi + 1]

    def _restart_phase(self) -> None:
        """Kernel rows at the phase's start, which is also the previous phase of the first cycle."""
        kernel_rows(self._kern, self._cfg, self._phase.s)
        remember_phase(self._kern, self._phase.x, self._cfg)
        self._vec[VEC.undelivered] = 0.0  # goal moves the paper's updates left undone (§5.13)
        self._acc_valid = False

    def _acceleration(self) -> FloatArray:
        """Eq. (1) at the current state (:func:`~.dmp_pp_cycle.acceleration`), a copy."""
        acceleration(self.W, self._kern, self._vec, self._cfg, self._phase.x)
        self._acc_valid = True
        return self._acc_row.copy()

    def _to_weight_space(self, z: FloatArray) -> FloatArray:
        """Map a position (n,) or positions (L, n) to weight space."""
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        return (z - self._y0) @ self._KsinvT + self.yd0_

    def _from_weight_space(self, w: FloatArray) -> FloatArray:
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        return (w - self.yd0_) @ self._KsT + self._y0

    def _set_acceleration_rows(self, sd: float) -> None:
        """The rows whose products with ``W`` are the reference's accelerations, into ``kern``.

        ``phi''(s_j) sdot^2`` on the prior grid's phases, then the phase tail's braking
        at ``s = 1``, ``phi'(1) d2 sdot`` (``sddot = -d2 sdot`` there, so a reference
        arriving with speed ``y_s'(1)`` accelerates by ``y_s'(1) d2 sdot``;
        docs/method.md §5.13): the last rows of ``kern``; the largest norm of the rows
        from each one on (a bound for
        :func:`~dmpbench.variants.compiled.late_goal.paper_update_effect`) ends ``cfg``.
        """
        rows = np.vstack([self._ddphi_grid * (sd * sd), self._dphi1 * (self.d2 * sd)])
        norms = np.sqrt((rows * rows).sum(axis=1))
        self._kern[len(KERN) :] = rows
        self._cfg[CFG_SIZE:] = np.maximum.accumulate(norms[::-1])[::-1]

    def _state_H(self) -> FloatArray:
        """The current-state constraints' columns ``H`` (N, 3) of the last :func:`state_rows`."""
        H = self._H
        H[...] = self._kern[KERN.ht : KERN.ht + 3].T
        return H

    def _scaling_T(self) -> FloatArray | None:
        """``K_s^T``, or None when ``K_s = I`` (the fast paths skip the product)."""
        return None if self._identity_scaling else self._KsT
