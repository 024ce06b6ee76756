"""Settings of the kinematic-limits MPC, one solve's result, and its horizon grid.

The weights, tolerances and the six switches of documented deviations are explained in
docs/method.md §7; the defaults are those of Fig. 6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.inputs import FloatArray, integer


@dataclass(frozen=True)
class MPCSettings:
    """Weights and tolerances of the MPC (docs/method.md §7 / docs/method-scenarios.md §4 defaults).

    ``resolve_kernels``, ``release_boxes``, ``relax_current_limits``,
    ``limit_executed_point`` and ``eps_dual_inf`` are the documented deviations
    of docs/method.md §7.
    """

    n_kernels: int = 30
    kernel_width: float = 1.5
    truncate: float = 1e-8
    horizon: int = 10
    horizon_dt: float = 0.1
    q_pos: float = 0.0
    q_vel: float = 1.0
    slack_cost: tuple[float, float, float] = (1e5, 1e2, 1.0)
    regularization: float = 1e-6
    final_cost: tuple[float, float, float] = (1e3, 1e2, 1e1)
    final_tol: tuple[float, float, float] = (1e-4, 1e-3, 1e-1)
    via_cost: float = 1e3
    via_tol: float = 1e-3
    max_via: int = 3
    eps_abs: float = 1e-3
    eps_rel: float = 1e-5
    max_iter: int = 12000
    slack_violation_tol: float = 5e-4
    eps_dual_inf: float = 1e-10
    polishing: bool = False
    relax_current_limits: bool = True
    limit_executed_point: bool = True
    resolve_kernels: bool = True
    release_boxes: bool = True

    def __post_init__(self) -> None:
        for name in ("n_kernels", "horizon", "max_via", "max_iter"):  # the int fields
            object.__setattr__(self, name, integer(getattr(self, name), f"MPC setting '{name}'"))
        if self.horizon < 2:
            raise ValueError(f"MPC horizon must be an integer >= 2, got {self.horizon!r}")
        if not self.horizon_dt > 0:
            raise ValueError(f"MPC horizon_dt must be > 0, got {self.horizon_dt!r}")


@dataclass
class MPCSolution:
    """One MPC solve: weights ``w`` (N, n), slacks (3, n), OSQP status and wall time."""

    w: FloatArray
    slack: FloatArray
    status: str
    ok: bool
    solve_time: float
    iterations: int


def horizon_grid(settings: MPCSettings, sdot_d: float) -> tuple[int, float, float]:
    """Horizon points ``N_h``, their spacing ``h`` [s] and quadrature weight ``h / h_0``.

    docs/method.md §7: ``N_h = 10`` points ``h_0 = 0.1 s`` apart, a window of
    ``T_h = (N_h - 1) h_0 = 0.9 s``.  With ``resolve_kernels`` the window is
    kept but sampled at least once per kernel spacing ``Δc = 1/(N - 1)`` in
    phase: ``N_h' = ⌈T_h ṡ_d / Δc⌉ + 1`` points ``h = T_h / (N_h' - 1)``
    apart whenever ``ṡ_d h_0 > Δc`` (motions shorter than
    ``h_0 / Δc = 2.9 s`` for 30 kernels), else that 10-point grid unchanged.
    Each point's tracking and slack costs are weighted by ``h / h_0``
    (the same quadrature of the window's time integral as the 10-point grid).
    """
    H, h = int(settings.horizon), float(settings.horizon_dt)
    dc = 1.0 / (settings.n_kernels - 1)
    if settings.resolve_kernels and sdot_d * h > dc:
        span = (H - 1) * h
        H = math.ceil(span * sdot_d / dc - 1e-9) + 1
        h = span / (H - 1)
    return H, h, h / settings.horizon_dt
