"""The kinematic-limits QP: a velocity-tracking MPC (paper Sec. 4.4, Figs. 5-6).

A reference generator (DMP++, or the GMP with classical scaling) gives ``(y_s, ẏ_s)`` on a
horizon; every control cycle the MPC re-plans the weights of a separate truncated GMP (plus
one slack per derivative order and DoF) so that the plan tracks the reference within soft and
hard position, velocity and acceleration limits, reaches the final state and passes the
via-points.  The formulation, the plant it drives, how failures are reported and the six
documented deviations (the switches of :class:`MPCSettings`) are in docs/method.md §7.

The sparse QP is built once per execution; each cycle only the values of ``P``, ``A``, ``q``,
``l`` and ``u`` change (computed by the compiled :mod:`dmpbench.variants.compiled.mpc_qp`)
and OSQP is warm-started from the previous primal and dual solution.
"""

from __future__ import annotations

import time

import numpy as np
import osqp
import scipy.sparse as sp

from ..compiled.mpc_qp import qp_data, qp_regressors, qp_settings, solution_check, time_rows
from ..core.inputs import FloatArray
from ..core.kernels import GaussianBasis
from .bounds import KinematicLimits
from .settings import MPCSettings, MPCSolution, horizon_grid

_OK = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


class KinematicLimitsMPC:
    """The QP of docs/method.md §7, built once and updated in place every cycle.

    Each cycle's data (``q``, ``l``, ``u`` and the values of ``P`` and ``A``) are
    computed by :meth:`prepare` (the compiled :func:`qp_regressors` and
    :func:`qp_data` around two BLAS products) and handed to OSQP with
    ``update(q=..., l=..., u=..., Px=..., Ax=...)``; OSQP is warm-started from
    the previous primal/dual solution.

    Parameters
    ----------
    n_dof : int
        Number of DoFs.
    limits : KinematicLimits
        Soft limits and slack bounds.
    sdot_d : float
        Nominal phase speed ``1/T_f`` (for the final-state rows and the horizon grid).
    settings : MPCSettings

    Attributes
    ----------
    horizon : int
        Number of horizon points ``N_h`` actually used (see :func:`horizon_grid`).
    horizon_dt : float
        Their spacing in time [s].
    point_weight : float
        Quadrature weight of each horizon point in the tracking and slack costs.
    """

    def __init__(
        self, n_dof: int, limits: KinematicLimits, sdot_d: float, settings: MPCSettings
    ) -> None:
        self.n = n = int(n_dof)
        self.cfg = cfg = settings
        self.limits = limits
        self.basis = GaussianBasis(cfg.n_kernels, cfg.kernel_width, truncate=cfg.truncate)
        self.horizon, self.horizon_dt, self.point_weight = horizon_grid(cfg, sdot_d)
        N, H, V = cfg.n_kernels, self.horizon, cfg.max_via
        self.N = N
        self.kernel_spacing = 1.0 / (N - 1)
        self.nw = N * n
        self.nx = self.nw + 3 * n  # w, then the slacks σ order-major (column nw + o n + d)
        # row layout per DoF block (all DoFs share the regressors):
        # limits (3 (N_h + 1): per order the N_h horizon points, then the executed point)
        # | final state (3) | current state (3) | via-points (3 V)
        self.n_limit_points = L = H + 1
        self._r_lim, self._r_fin, self._r_cur, self._r_via = 0, 3 * L, 3 * L + 3, 3 * L + 6
        self.rows_per_dof = 3 * L + 6 + 3 * V
        self._r_box = self.rows_per_dof * n  # |σ| <= σ̄ (3n)
        self.m = self._r_box + 3 * n
        nx, m = self.nx, self.m
        # the dense P over A (qp_data writes their kernel blocks; the slack parts are fixed)
        self._W = np.zeros((nx + m, nx))
        P, A = self._W[:nx], self._W[nx:]
        # constant parts: slack columns of the limit rows, slack box rows, slack cost
        for d in range(n):
            base = d * self.rows_per_dof
            for o in range(3):
                A[base + o * L : base + (o + 1) * L, self.nw + o * n + d] = -1.0
        for j in range(3 * n):
            A[self._r_box + j, self.nw + j] = 1.0
        slack_w = H * self.point_weight * np.repeat(np.asarray(cfg.slack_cost, dtype=float), n)
        P[self.nw :, self.nw :] = np.diag(2.0 * (slack_w + cfg.regularization))
        phi1, d1, d2 = self.basis.derivatives(1.0)
        final_rows = np.vstack([phi1, d1 * sdot_d, d2 * sdot_d * sdot_d])
        fc = np.asarray(cfg.final_cost, dtype=float)
        self._fin = np.vstack([final_rows, final_rows.T @ (fc[:, None] * final_rows)])
        # sparsity: dense kernel blocks, fixed for the whole run
        pattern_A = A != 0
        for d in range(n):
            base = d * self.rows_per_dof
            pattern_A[base : base + self.rows_per_dof, d * N : (d + 1) * N] = True
        pattern_P = np.zeros((nx, nx), dtype=bool)
        for d in range(n):
            pattern_P[d * N : (d + 1) * N, d * N : (d + 1) * N] = True
        pattern_P[self.nw :, self.nw :] = np.eye(3 * n, dtype=bool)
        pattern_P = np.triu(pattern_P)
        P_rows, P_cols = self._csc_index(pattern_P)
        A_rows, A_cols = self._csc_index(pattern_A)
        # where P_x and A_x are read from W, in CSC order
        self._idx = np.array(
            [np.concatenate([P_rows, nx + A_rows]), np.concatenate([P_cols, A_cols])]
        )
        self._A_csc = sp.csc_matrix(pattern_A.astype(float))
        self._P_csc = sp.csc_matrix(pattern_P.astype(float))
        # the cycle's data [q | l | u | P_x | A_x], written by qp_data; the solver gets views
        nP = P_rows.size
        self._out = np.zeros(nx + 2 * m + nP + A_rows.size)
        self._q = self._out[:nx]
        self._l = self._out[nx : nx + m]
        self._u = self._out[nx + m : nx + 2 * m]
        self._Px = self._out[nx + 2 * m : nx + 2 * m + nP]
        self._Ax = self._out[nx + 2 * m + nP :]
        sl = limits.slack.ravel()  # order-major, matches the slack columns
        self._l[self._r_box :] = -sl
        self._u[self._r_box :] = sl
        self._slack_bound = sl + cfg.slack_violation_tol
        self._limits = np.stack([limits.lower, limits.upper])
        c = self.point_weight
        self._cfg = qp_settings(
            q_vel=c * cfg.q_vel,
            q_pos=c * cfg.q_pos,
            regularization=cfg.regularization,
            final_cost=cfg.final_cost[0],
            via_cost=cfg.via_cost,
            via_tol=cfg.via_tol,
            final_tol=cfg.final_tol,
        )
        b = self.basis
        #: The basis's scalars ``(h, normalizer eps, truncation, s_min, s_max)`` as the compiled
        #: time regressors take them (with :attr:`basis` ``.centers``).
        self.basis_scalars = (float(b.h), b.normalizer_eps, b.params[3], b.s_min, b.s_max)
        # time regressors of prepare(): horizon points, executed point, current phase, via-points
        self._R = np.zeros((3, H + 2 + V, N))
        self._refs = np.zeros((2, H, n))
        self._solver: osqp.OSQP | None = None
        self.goal = np.zeros(n)

    @property
    def current_rows(self) -> FloatArray:
        """Time regressors ``[φ, φ̇, φ̈]`` (3, N) at the current phase of the last :meth:`prepare`."""
        return self._R[:, self.horizon + 1]

    @staticmethod
    def _csc_index(pattern: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = sp.csc_matrix(pattern.astype(float))
        cols = np.repeat(np.arange(pattern.shape[1]), np.diff(m.indptr))
        return m.indices.copy(), cols

    def regressors(
        self, s: FloatArray, sdot: FloatArray, sddot: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``φ, φ̇, φ̈`` in time at phases ``s`` (M,) with speeds/accelerations (M,).

        Returns
        -------
        tuple of numpy.ndarray
            Each (M, N) (compiled :func:`time_rows` per phase).
        """
        s, sdot, sddot = np.broadcast_arrays(
            *(np.asarray(a, dtype=float) for a in (s, sdot, sddot))
        )
        out = np.empty((s.size, 3, self.N))
        for k, (sk, vk, ak) in enumerate(zip(s.ravel(), sdot.ravel(), sddot.ravel(), strict=True)):
            time_rows(
                float(sk), float(vk), float(ak), self.basis.centers, self.basis_scalars, out[k]
            )
        shape = (*s.shape, self.N)
        return out[:, 0].reshape(shape), out[:, 1].reshape(shape), out[:, 2].reshape(shape)

    def evaluate(
        self, w: FloatArray, s: float, sdot: float, sddot: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity, acceleration of the planned GMP ``w`` (N, n) at one phase.

        Raises
        ------
        ValueError
            Unless ``w`` has shape (N, n).
        """
        w = np.asarray(w, dtype=float)
        if w.shape != (self.N, self.n):
            raise ValueError(f"plan weights must have shape {(self.N, self.n)}, got {w.shape}")
        rows = np.empty((3, self.N))
        time_rows(float(s), float(sdot), float(sddot), self.basis.centers, self.basis_scalars, rows)
        out = self.command(w, rows)
        return out[0], out[1], out[2]

    @staticmethod
    def command(w: FloatArray, rows: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """``[φᵀ w, φ̇ᵀ w, φ̈ᵀ w]`` (3, n): the plan ``w`` (N, n) at time regressors ``rows`` (3, N).

        Three vector-matrix products (BLAS), one per order, into ``out`` if given.
        """
        if out is None:
            out = np.empty((3, w.shape[1]))
        for o in range(3):
            np.matmul(rows[o], w, out=out[o])
        return out

    def solve(
        self,
        s_h: FloatArray,
        sdot_h: FloatArray,
        sddot_h: FloatArray,
        ref_pos: FloatArray,
        ref_vel: FloatArray,
        current: tuple[float, float, float, FloatArray, FloatArray, FloatArray],
        via: list[tuple[float, FloatArray]],
        period: float = 0.0,
        executed: tuple[float, float, float] | None = None,
    ) -> MPCSolution:
        """Update the QP for this cycle and solve it (warm-started).

        Parameters
        ----------
        s_h, sdot_h, sddot_h : numpy.ndarray, shape (N_h,)
            Horizon phases, phase speeds and accelerations (``N_h`` = :attr:`horizon`).
        ref_pos, ref_vel : numpy.ndarray, shape (N_h, n)
            Reference position and velocity at the horizon phases.
        current : tuple
            ``(s, ṡ, s̈, y, ẏ, ÿ)`` of the plant now.
        via : list of (s_v, y_v)
            Active via-points with ``s_v >= s`` (at most ``max_via`` are used).
        period : float
            Phase advance ``ṡ Δt`` of this control period.  With
            ``release_boxes`` a via-point box with ``s_v - s < ṡ Δt`` and the
            final-state box once ``1 - s < max(Δc, ṡ Δt)`` are released (their
            cost terms stay; docs/method.md §7, deviation 2).
        executed : (s, ṡ, s̈), optional
            Phase at the end of this control period, where the plant's next
            state is read off the plan.  With ``limit_executed_point`` the
            limits are imposed there too (docs/method.md §7, deviation 5);
            ``None`` leaves those rows inactive.

        Raises
        ------
        ValueError
            If an array does not have the shape given above.
        """
        H, n = self.horizon, self.n
        hz = np.empty((3, H + 1))
        for k, a in enumerate((s_h, sdot_h, sddot_h)):
            a = np.asarray(a, dtype=float)
            if a.shape != (H,):
                raise ValueError(f"horizon phases must have shape ({H},), got {a.shape}")
            hz[k, :H] = a
            hz[k, H] = a[0] if executed is None else executed[k]
        s, sd, sdd, y, dy, ddy = current
        state = np.empty((3, n))
        for o, a in enumerate((y, dy, ddy)):
            state[o] = a  # broadcasts a scalar for n = 1; a wrong length raises
        self.prepare(
            hz, ref_pos, ref_vel, state, self.via_array(via), period, executed is not None,
            (float(s), float(sd), float(sdd)),
        )  # fmt: skip
        return self.solve_prepared()

    def via_array(self, via: list[tuple[float, FloatArray]]) -> FloatArray:
        """The via-point rows ``[s_v, y_v]`` the QP uses: the first ``max_via`` by phase.

        Parameters
        ----------
        via : list of (s_v, y_v)
            Active via-points (``y_v`` of shape (n,)).

        Returns
        -------
        numpy.ndarray, shape (k, 1 + n)
        """
        chosen = sorted(via, key=lambda v: v[0])[: self.cfg.max_via]
        out = np.empty((len(chosen), 1 + self.n))
        for k, (sv, yv) in enumerate(chosen):
            out[k, 0] = sv
            out[k, 1:] = yv
        return out

    def prepare(
        self,
        hz: FloatArray,
        ref_pos: FloatArray,
        ref_vel: FloatArray,
        state: FloatArray,
        via: FloatArray,
        period: float,
        has_executed: bool,
        phase: tuple[float, float, float] | None = None,
    ) -> None:
        """Compute this cycle's QP data for :meth:`solve_prepared`.

        The regressors (:func:`qp_regressors`), the products ``H_vᵀ H_v`` and
        ``H_vᵀ ẏ_s`` of the horizon's velocity rows (and the position ones if
        ``q_pos > 0``), the data (:func:`qp_data`).  The products are numpy's
        (BLAS): OSQP's result is sensitive to their last bits, and these are
        the ones the formulation was validated with.

        Parameters
        ----------
        hz : numpy.ndarray, shape (3, N_h + 1)
            ``(s, ṡ, s̈)`` at the horizon points, then at the executed point
            (:func:`predict_phases`).
        ref_pos, ref_vel : array_like, shape (N_h, n)
            Reference position and velocity at the horizon phases.
        state : numpy.ndarray, shape (3, n)
            The plant's ``(y, ẏ, ÿ)`` now.
        via : numpy.ndarray, shape (k, 1 + n)
            :meth:`via_array` of the active via-points.
        period : float
            Phase advance ``ṡ Δt`` of this control period (see :meth:`solve`).
        has_executed : bool
            Whether ``hz[:, -1]`` is the executed point (else its rows are inactive).
        phase : (s, ṡ, s̈), optional
            The current phase (default: the first horizon point ``hz[:, 0]``).

        Raises
        ------
        ValueError
            If an array does not have the shape given above (the compiled
            functions do not check indices).
        """
        cfg, H, n = self.cfg, self.horizon, self.n
        ref_pos = np.ascontiguousarray(ref_pos, dtype=float)
        ref_vel = np.ascontiguousarray(ref_vel, dtype=float)
        if ref_pos.shape != (H, n) or ref_vel.shape != (H, n):
            raise ValueError(
                f"reference position and velocity must have shape {(H, n)}, "
                f"got {ref_pos.shape} and {ref_vel.shape}"
            )
        if hz.shape != (3, H + 1) or state.shape != (3, n):
            raise ValueError(f"need phases (3, {H + 1}) and a state (3, {n}), got {hz.shape}, "
                             f"{state.shape}")  # fmt: skip
        if via.ndim != 2 or via.shape[1] != 1 + n or via.shape[0] > cfg.max_via:
            raise ValueError(
                f"via-point rows must be (k <= {cfg.max_via}, {1 + n}), got {via.shape}"
            )
        s, sd, sdd = (float(hz[0, 0]), float(hz[1, 0]), float(hz[2, 0])) if phase is None else phase
        use_exec = bool(has_executed and cfg.limit_executed_point)
        R, refs = self._R, self._refs
        qp_regressors(
            hz, ref_pos, ref_vel, self.goal, via, s, sd, sdd, use_exec, self.basis.centers,
            self.basis_scalars, R, refs,
        )  # fmt: skip
        Hv = R[1, :H]
        HvHv, HvV = Hv.T @ Hv, Hv.T @ refs[1]
        if cfg.q_pos:
            Hp = R[0, :H]
            HpHp, HpY = Hp.T @ Hp, Hp.T @ refs[0]
        else:
            HpHp, HpY = HvHv, HvV  # not read (q_pos = 0)
        release = cfg.release_boxes
        qp_data(
            HvHv, HvV, HpHp, HpY, R, state, via, self.goal, s,
            period if release else 0.0,
            max(self.kernel_spacing, period) if release else 0.0,
            use_exec, bool(cfg.relax_current_limits), int(cfg.max_via),
            self._fin, self._limits, self._cfg, self._W, self._idx, self._out,
        )  # fmt: skip

    def solve_prepared(self) -> MPCSolution:
        """Hand the data of :meth:`prepare` to OSQP and solve (warm-started).

        The first call sets the solver up; later ones
        ``update(q=..., l=..., u=..., Px=..., Ax=...)`` it (fixed sparsity).
        """
        cfg, n, N = self.cfg, self.n, self.N
        if self._solver is None:
            self._A_csc.data[:] = self._Ax
            self._P_csc.data[:] = self._Px
            self._solver = osqp.OSQP()
            self._solver.setup(
                self._P_csc,
                self._q,
                self._A_csc,
                self._l,
                self._u,
                eps_abs=cfg.eps_abs,
                eps_rel=cfg.eps_rel,
                max_iter=cfg.max_iter,
                warm_starting=True,
                polishing=cfg.polishing,
                eps_dual_inf=cfg.eps_dual_inf,
                verbose=False,
            )
        else:
            self._solver.update(q=self._q, l=self._l, u=self._u, Px=self._Px, Ax=self._Ax)
        t0 = time.perf_counter()
        res = self._solver.solve(raise_error=False)
        elapsed = time.perf_counter() - t0
        status = res.info.status_val
        x = res.x
        ok = status in _OK and x is not None
        check = solution_check(x, self.nw, self._slack_bound) if ok else 1
        if check == 1:
            ok = False
            x = np.full(self.nx, np.nan)
        w = x[: self.nw].reshape(n, N).T.copy()
        slack = x[self.nw :].reshape(3, n).copy()
        if check == 2:
            ok = False
            status_name = "slack limit exceeded"
        else:
            status_name = str(res.info.status)
        return MPCSolution(w, slack, status_name, bool(ok), elapsed, int(res.info.iter))
