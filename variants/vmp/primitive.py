"""VMP (Zhou et al. 2019) as adapted in the DMP++ paper (eq. (18)) and its MATLAB code.

See docs/method.md §6.

Model (paper eq. (18))::

    y(s) = f_p(s) + A^T phi_2(s),      phi_2(s) = [1, s, s^2, s^3, s^4, s^5]^T

with ``f_p = W^T phi(s)`` the GMP of docs/method.md §1 (N = 25, a_h = 1.5, least
squares) *without* any scaling or offset, and ``A`` (6, n) re-solved

* at :meth:`VMP.start`, between ``(0, y_0, 0, 0)`` and ``(1, g, 0, 0)``;
* at every control step, with the **continuity rule**: the left end is the
  current point ``s_1 = s`` (or ``s_1 = s_2 - 5e-3`` if ``|s_1 - s_2| < 5e-3``)
  with position, velocity and acceleration taken from the current reference
  (the old ``A``); the right end is the next entry ``i_2`` of the via-point list
  (start, goal and all registered via-points, sorted by phase), the first from
  the second entry on with ``s_{v,i_2} > s`` (the last one if there is none);
* right after a via-point group is added.

``A`` is the exact solution of the 6x6 system "position, velocity and
acceleration of ``A^T phi_2`` at ``s_1`` and ``s_2`` equal the residuals
``h = y_v - f_p``, ``dh = dy_v - df_p``, ``ddh = ddy_v - ddf_p``" (rows taken
with the current ``sdot`` and ``sddot = 0``).  Every row and its value carry
the same factor ``sdot`` or ``sdot^2``, so the system is solved in the phase
domain, where it is independent of ``sdot``.  Registered via-points carry the
demo's velocity and acceleration at their phase (``W^T phi'(s_v) sdot``,
``W^T phi''(s_v) sdot^2``), i.e. zero derivative residuals; the start and
the goal carry zero velocity and acceleration.

Numerics (our implementation choice, not a change of the model): the quintic
``A^T phi_2(s)`` is stored in the equivalent local basis
``sum_k b_k sigma^k`` with ``sigma = (s - s_1)/(s_2 - s_1)``.  There the 6x6
system is triangular up to one constant 3x3 block whose inverse is computed
once, so a re-solve is a few vector operations, exact, and well conditioned
even for the 5e-3 minimum gap (the monomial system has a condition number
around 1e13 there).  :attr:`VMP.A` returns the monomial coefficients.

Via-point phases (docs/method.md §6, differs from DMP++): a *forward* sequential search,
for ``l = 1..L`` over 60 samples from the previous phase (initially the
current one) to 1, of the closest point of the classically scaled demo
``K_s (f_p(s) - f_p(0)) + y_0``, ``K_s = diag((g - y_0) ./ (f_p(1) - f_p(0)))``.
Removing a group just deletes its entries.  A given via-point phase beyond
``1 - min_gap`` is refused at :meth:`set_via_points` with a ValueError: the goal
holds phase 1, and a via-point sorted after it would replace the goal as the
last right end (measured: the motion ended on the via-point 0.64 m from the
goal with a 1.3e3 m/s^2 spike).  (Searched phases are not checked: a point at
or near the goal may be assigned phase 1.)

Execution is kinematic: the state is the reference at the current
``(s, sdot, sddot)`` of the canonical system (paper eq. (5), d1 = 30), no
transformation system is integrated.  A step is one call of the compiled
:func:`dmpbench.variants.compiled.vmp_step.vmp_cycle` (re-solve, phase, state); the
via-point search is :class:`dmpbench.variants.core.phase_search.GMPPath`'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb
from typing import Any

import numpy as np

from ..compiled import phase_search, vmp_step
from ..compiled.addresses import rows_address
from ..compiled.entry_points import NativeCall, warm
from ..compiled.vmp_step import (
    ROWS,
    STATE,
    hermite,
    pack,
    packed_address,
    quintic_table,
    recurrence_ratio,
    views,
    vmp_cycle,
    vmp_solve,
)
from ..core.canonical import CanonicalSystem, canonical_gains
from ..core.gmp import GMP
from ..core.inputs import integer_at_least
from ..core.phase_search import GMPPath, search_phases
from ..core.reference import PhaseReferenceVariant
from ..core.scaling import DiagonalScaling
from ..interface import Changes, Demo, FloatArray, State
from ..state_pool import AddressedPooledStep, hook_replaced

#: The compiled cycle, called past the dispatcher's type lookup once loaded (its arguments are
#: the execution's own arrays, :class:`~dmpbench.variants.compiled.entry_points.NativeCall`)
#: by the regular step, :class:`~dmpbench.variants.state_pool.AddressedPooledStep`.
_VMP_CYCLE = NativeCall(vmp_cycle)
#: The address of a pooled state's rows
#: (:class:`~dmpbench.variants.state_pool.AddressedPooledStep`).
_ROWS_ADDRESS = NativeCall(rows_address)


def _rows_address(rows: FloatArray) -> int:
    """The address of a pooled state's rows (a module function: the pool pickles it)."""
    return int(_ROWS_ADDRESS.call(rows))


def poly_basis(s: float) -> FloatArray:
    """Rows ``(phi_2(s), phi_2'(s), phi_2''(s))`` of the quintic, shape (3, 6) (eq. (18))."""
    p = s ** np.arange(6.0)
    d1 = np.array([0.0, 1.0, 2.0 * s, 3.0 * p[2], 4.0 * p[3], 5.0 * p[4]])
    d2 = np.array([0.0, 0.0, 2.0, 6.0 * s, 12.0 * p[2], 20.0 * p[3]])
    return np.vstack([p, d1, d2])


def monomial(s1: float, gap: float, b: FloatArray) -> FloatArray:
    """``sum_k b_k ((s - s1)/gap)^k`` in the monomial basis ``phi_2(s)``: ``A`` (6, n)."""
    # sigma^k = ((s - s1)/gap)^k expanded with the binomial theorem.
    A = np.zeros_like(b)
    for k in range(6):
        for j in range(k + 1):
            A[j] += b[k] * comb(k, j) * (-s1) ** (k - j) / gap**k
    return A


@dataclass
class _ViaGroup:
    phases: FloatArray  # (L,)
    points: FloatArray  # (L, n)
    residuals: FloatArray  # (L, 3, n): (y_v - f_p, 0, 0) in the phase domain


class VMP(PhaseReferenceVariant):
    """Via-point movement primitive: GMP plus a re-solved 5th-order polynomial (docs/method.md §6).

    Parameters
    ----------
    n_kernels : int
        Number of Gaussian kernels of ``f_p`` (25).
    kernel_width : float
        Kernel std scaling ``a_h`` (1.5).
    d1, d2, k2 : float
        Canonical system gains of eq. (5) (30, 100, 2000).
    n_search : int
        Samples of the forward via-point phase search (60).
    min_gap : float
        Minimum phase distance of the left end from the right end (5e-3).
    continuity : bool
        Re-solve from the current point at every step (the paper's rule;
        default).  ``False`` solves between the two via-points enclosing the
        current phase (the original, static VMP).
    """

    name = "vmp"
    label = "VMP"
    basis_parameter = "n_kernels"
    capabilities = frozenset({"online_goal", "via_points"})

    def __init__(
        self,
        n_kernels: int = 25,
        kernel_width: float = 1.5,
        d1: float = 30.0,
        d2: float = 100.0,
        k2: float = 2000.0,
        n_search: int = 60,
        min_gap: float = 5e-3,
        continuity: bool = True,
    ) -> None:
        super().__init__()
        self.n_search = integer_at_least(n_search, "n_search", 2)
        if not 0.0 < min_gap < 1.0:
            raise ValueError(f"min_gap must be in (0, 1), got {min_gap!r}")
        self.n_kernels = int(n_kernels)
        self.kernel_width = float(kernel_width)
        self.min_gap = float(min_gap)
        self.continuity = bool(continuity)
        self.d1, self.d2, self.k2 = self._canonical_gains = canonical_gains(d1, d2, k2)

    # ------------------------------------------------------------------ fit
    def _fit(self, demo: Demo) -> None:
        self.gmp_ = GMP.fit(demo, self.n_kernels, self.kernel_width)
        self.basis_ = self.gmp_.basis
        self.W_ = self.gmp_.W
        self._fp_rows0 = np.vstack(self.basis_.derivatives(0.0)) @ self.W_  # (3, n)
        self._fp_rows1 = np.vstack(self.basis_.derivatives(1.0)) @ self.W_
        self._search_scaling = DiagonalScaling()
        warm(vmp_step, phase_search)  # the cycle's and the search's machine code, not in a step

    # ---------------------------------------------------------------- start
    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        phase = CanonicalSystem(*self._canonical_gains)
        phase.check_duration(duration)
        phase.reset(duration)
        centers, h, eps, trunc = self.basis_.params
        N = centers.shape[0]
        x = np.zeros(STATE.centers + N)
        x[: STATE.s1] = phase.x
        x[STATE.min_gap], x[STATE.continuity] = self.min_gap, float(self.continuity)
        x[STATE.h], x[STATE.eps], x[STATE.trunc] = h, eps, trunc
        x[STATE.ratio] = recurrence_ratio(centers, float(h))
        x[STATE.s_min], x[STATE.s_max], x[STATE.n] = self.basis_.s_min, self.basis_.s_max, N
        x[STATE.dof] = y0.shape[0]
        x[STATE.centers :] = centers
        w = np.zeros((ROWS.w + N, y0.shape[0]))
        w[ROWS.w :] = self.W_
        self._phase, self._x, self._w = phase, x, w
        self._out_shape = (3, y0.shape[0])
        self._steps: AddressedPooledStep | None = None  # the regular step, made below
        self._groups: dict[str, _ViaGroup] = {}
        self._start_res = -self._fp_rows0
        self._start_res[0] += y0
        self._set_goal(goal)  # packs the via-point list into x and w
        # init (docs/method.md §6): one segment from (0, y0, 0, 0) to (1, g, 0, 0)
        hermite(0.0, self._start_res, 1.0, self._goal_res, self._w[ROWS.b : ROWS.b + 6])
        self._x[STATE.s1], self._x[STATE.gap] = 0.0, 1.0
        out = np.empty(self._out_shape)
        vmp_cycle(packed_address(self._e), rows_address(out), 0.0)
        _VMP_CYCLE.resolve()
        _ROWS_ADDRESS.resolve()
        self._steps = AddressedPooledStep(
            y0.shape[0], _VMP_CYCLE, self._e, _rows_address, packed_address
        )
        # the pooled call directly only for this class's own _step (an override runs)
        self._regular = None if hook_replaced(self, _OWN_STEP) else self._steps
        return State(0.0, phase.s, out[0], out[1], out[2])

    def _set_goal(self, goal: FloatArray) -> None:
        self._g = goal
        self._goal_res = -self._fp_rows1
        self._goal_res[0] += goal
        self._rebuild_list()

    def _rebuild_list(self) -> None:
        """The sorted via-point list, phases (m,) and residuals (m, 3, n), packed into x, w."""
        phases = [np.array([0.0, 1.0])]
        res = [np.stack([self._start_res, self._goal_res])]
        for g in self._groups.values():
            phases.append(g.phases)
            res.append(g.residuals)
        ph = np.concatenate(phases)
        order = np.argsort(ph, kind="stable")
        # x and w are views of the one packed vector e the cycle takes
        self._e, self._x, self._w = pack(self._x, self._w, ph[order], np.concatenate(res)[order])
        self._phase.x = self._x[: STATE.s1]  # the phase state, advanced in place by the cycle
        if self._steps is not None:  # the regular step calls the cycle on the new vector
            self._steps.hold(self._e)

    def __setstate__(self, state: dict[str, Any]) -> None:
        """After ``copy.deepcopy`` or unpickling: ``x``, ``w`` and the phase state are views of
        the packed vector again (a copied view is no view of the copied vector)."""
        self.__dict__.update(state)
        if "_e" in state and "_phase" in state:
            self._x, self._w = views(self._e, self._out_shape[1])
            self._phase.x = self._x[: STATE.s1]
            steps = getattr(self, "_steps", None)
            if steps is not None:  # the copied pool holds the copied vector: make sure of it
                steps.hold(self._e)

    # ------------------------------------------------------------- helpers
    def _solve(self, s: float) -> None:
        """Re-solve ``A`` at phase ``s`` (continuity rule, docs/method.md §6)."""
        vmp_solve(self._x, self._w, s)

    def _search_phases(
        self, points: FloatArray, s_now: float, goal: FloatArray | None = None
    ) -> FloatArray:
        """Forward sequential search against the classically scaled demo (docs/method.md §6)."""
        assert self._y0 is not None  # Variant.start() sets it before the hooks run
        fp0 = self._fp_rows0[0]
        g = self._g if goal is None else goal
        Ks = self._search_scaling.matrix(self._fp_rows1[0] - fp0, g - self._y0)
        # (f_p - f_p(0)) K_s^T + y0: the diagonal K_s multiplies each DoF by its factor only
        path = GMPPath(self.basis_, self.W_, shift=fp0, matrix=Ks.T, offset=self._y0)
        return search_phases(path, points, s_now, self.n_search)

    def _check_via_phases(self, phases: FloatArray, group: str) -> None:
        """A via-point must come before the goal's phase 1 by at least ``min_gap``."""
        last = 1.0 - self.min_gap
        if np.any(phases > last):
            raise ValueError(
                f"vmp: phases of group '{group}' must be <= 1 - min_gap = {last:g} (the goal "
                f"holds phase 1; a via-point there would replace it), got {phases.max():g}"
            )

    def _add_group(self, name: str, points: FloatArray, phases: FloatArray) -> None:
        res = np.zeros((points.shape[0], 3, points.shape[1]))
        res[:, 0] = points - self.basis_.values(phases) @ self.W_
        self._groups[name] = _ViaGroup(phases.copy(), points.copy(), res)

    # ----------------------------------------------------------- public info
    def _phase_reference(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``f_p + A^T phi_2`` and its phase derivatives with the current ``A``.

        Uses the segment being executed; beyond its right end the polynomial
        is extrapolated.
        """
        phi, d1, d2 = self.basis_.derivatives(s)
        s_flat = np.ascontiguousarray(s, dtype=float)
        b = self._w[ROWS.b : ROWS.b + 6]
        q = np.empty((s_flat.shape[0], 3, b.shape[1]))  # (M, 3, n)
        quintic_table(self._x[STATE.s1], self._x[STATE.gap], b, s_flat, q)
        return phi @ self.W_ + q[:, 0], d1 @ self.W_ + q[:, 1], d2 @ self.W_ + q[:, 2]

    @property
    def A(self) -> FloatArray:
        """The current polynomial coefficients ``A`` (6, n) of eq. (18) (monomial basis)."""
        self._require_started()
        return monomial(
            float(self._x[STATE.s1]), float(self._x[STATE.gap]), self._w[ROWS.b : ROWS.b + 6]
        )

    @property
    def segment(self) -> tuple[float, float]:
        """Phases ``(s_1, s_2)`` of the segment the current ``A`` was solved on."""
        self._require_started()
        s1, gap = float(self._x[STATE.s1]), float(self._x[STATE.gap])
        return s1, s1 + gap

    @property
    def via_point_phases(self) -> dict[str, FloatArray]:
        """Assigned phases of the active via-point groups."""
        return {k: g.phases.copy() for k, g in self._groups.items()}

    # ----------------------------------------------------------------- step
    def _step(self, dt: float, changes: Changes) -> State:
        steps = self._steps
        assert steps is not None  # made by _start
        if changes.goal is None and not changes.added and not changes.removed:
            return steps.step(self, dt)  # the regular cycle: one compiled call
        out = np.empty(self._out_shape)
        # Phases first: they depend on the new goal only (same values as searching
        # after the goal is set).
        added = {}
        for name, (points, phases) in changes.added.items():
            if phases is None:
                phases = self._search_phases(points, self._phase.s, changes.goal)
            added[name] = (points, phases)
        for name in changes.removed:
            del self._groups[name]
        if changes.goal is not None:
            self._set_goal(changes.goal)
        elif changes.removed:
            self._rebuild_list()
        s = self._phase.s
        for name, (points, phases) in added.items():
            self._solve(s)  # after the removals and goal change, or the previous addition
            self._add_group(name, points, phases)  # each addition re-solves at once ([M])
            self._rebuild_list()
        s = vmp_cycle(packed_address(self._e), rows_address(out), dt)  # the solve, phase and state
        steps.t += dt
        return State(steps.t, s, out[0], out[1], out[2])


#: The family's own ``_step``, recorded at import: a regular step runs instead of it only
#: while it is the hook in force (:func:`~dmpbench.variants.state_pool.hook_replaced`).
_OWN_STEP = VMP.__dict__["_step"]
