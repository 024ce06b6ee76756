"""M14 kinematic-limit metrics on synthetic trajectories with hand-computed violations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.metrics.registry import NotApplicable, evaluate, get
from dmpbench.scenarios.scenario import CellResult, Scenario
from dmpbench.variants import Demo, Trajectory

from dmpbench import metrics

T_END = 2.0
DT = 1e-3
LIMITS = {
    "position": (-1.0, 1.0),
    "velocity": (-2.0, 2.0),
    "acceleration": (-3.0, 3.0),
    "slack": (0.1, 0.2, 0.5),
}


def _trajectory(t: np.ndarray) -> Trajectory:
    """Signals with known excesses over ``LIMITS`` (each order set independently).

    - position ``1.2 - 0.4 |t - 1|``: a triangle 0.2 above ub = 1 on (0.5, 1.5);
    - velocity ``-2 - 0.5 t``: below lb = -2 by ``0.5 t`` the whole run;
    - acceleration ``4 sin(π t)``: beyond ±3 where ``|sin(π t)| > 3/4``.
    """
    y = 1.2 - 0.4 * np.abs(t - 1.0)
    dy = -2.0 - 0.5 * t
    ddy = 4.0 * np.sin(np.pi * t)
    return Trajectory(t=t, s=t / T_END, y=y[:, None], dy=dy[:, None], ddy=ddy[:, None])


def _cell(traj: Trajectory, limits=LIMITS, info=None) -> CellResult:
    extras = {} if limits is None else {"limits": limits}
    sc = Scenario(
        name="synthetic_limits",
        demo="synthetic",
        goal=(float(traj.y[-1, 0]),),
        y0=(float(traj.y[0, 0]),),
        dt=DT,
        duration=T_END,
        extras=extras,
    )
    return CellResult(sc, "synthetic", DEMO, traj, np.full(len(traj) - 1, 1e-5), info=info or {})


GRID = np.linspace(0.0, T_END, round(T_END / DT) + 1)
DEMO = Demo(GRID, GRID[:, None])  # unused by the limit metrics

# hand-computed integrals I_o = ∫ max(0, x - ub, lb - x) dt
I_POS = 0.5 * 1.0 * 0.2  # triangle: base 1 s, height 0.2 m
I_VEL = 0.25 * T_END**2  # ∫_0^2 0.5 t dt
_A = math.asin(0.75)  # 4 sin(π t) = 3 at π t = a, π - a (and the mirrored lobe)
I_ACC = 2.0 * ((8.0 / math.pi) * math.cos(_A) - 3.0 * (math.pi - 2.0 * _A) / math.pi)


def _commanded(rows: dict[str, float]) -> dict[str, float]:
    """The ``commanded.*`` rows (on the reported dy, ddy) without their prefix."""
    return {k.removeprefix("commanded."): v for k, v in rows.items() if k.startswith("commanded.")}


def test_integrated_violation_matches_the_hand_computed_integrals():
    v = _commanded(get("limit_violation_integrated").fn(_cell(_trajectory(GRID))))
    assert v["pos"] == pytest.approx(I_POS, rel=1e-9)  # piecewise linear, kinks on samples
    assert v["vel"] == pytest.approx(I_VEL, rel=1e-9)
    assert v["acc"] == pytest.approx(I_ACC, rel=1e-4)  # trapezoid on a smooth lobe
    assert v["max"] == max(v["pos"], v["vel"], v["acc"]) == v["vel"]


def test_max_violations_and_time_fraction_on_the_same_case():
    cell = _cell(_trajectory(GRID))
    soft = _commanded(get("limit_violation_soft").fn(cell))
    hard = _commanded(get("limit_violation_hard").fn(cell))
    assert soft["pos"] == pytest.approx(0.2) and hard["pos"] == pytest.approx(0.1)
    assert soft["vel"] == pytest.approx(1.0) and hard["vel"] == pytest.approx(0.8)
    assert soft["acc"] == pytest.approx(1.0, abs=1e-6) and hard["acc"] == pytest.approx(0.5)
    frac = _commanded(get("time_outside_soft_limits").fn(cell))
    assert frac["pos"] == pytest.approx(0.5, abs=DT)  # (0.5, 1.5) of 2 s
    assert frac["vel"] == pytest.approx(1.0, abs=DT)
    assert frac["acc"] == pytest.approx(2 * (math.pi - 2 * _A) / math.pi / T_END, abs=2 * DT)


def test_duplicated_time_stamps_do_not_change_the_integral():
    """The MATLAB Fig. 6 loop logs every sample twice (docs/method.md §7 quirk)."""
    tr = _trajectory(GRID)
    idx = np.repeat(np.arange(len(tr)), 2)
    dup = Trajectory(t=tr.t[idx], s=tr.s[idx], y=tr.y[idx], dy=tr.dy[idx], ddy=tr.ddy[idx])
    a = get("limit_violation_integrated").fn(_cell(tr))
    b = get("limit_violation_integrated").fn(_cell(dup))
    assert a == pytest.approx(b, rel=1e-12)


def test_within_limits_gives_zero_everywhere():
    t = GRID
    z = np.zeros((len(t), 1))
    tr = Trajectory(t=t, s=t / T_END, y=0.5 * np.sin(t)[:, None], dy=z, ddy=z)
    v = get("limit_violation_integrated").fn(_cell(tr))
    assert set(v.values()) == {0.0} and len(v) == 8


def test_executed_rows_measure_the_positions_not_the_reported_state():
    """Positions moving at 2.5 m/s (0.5 over the limit) while the variant reports standing still."""
    t = GRID
    z = np.zeros((len(t), 1))
    fast = Trajectory(t=t, s=t / T_END, y=(2.5 * t - 2.5)[:, None], dy=z, ddy=z)
    soft = get("limit_violation_soft").fn(_cell(fast))
    assert soft["vel"] == pytest.approx(0.5, rel=1e-9)  # executed: 2.5 m/s
    assert soft["commanded.vel"] == 0.0  # what it reported
    assert get("time_outside_soft_limits").fn(_cell(fast))["vel"] == pytest.approx(1.0, abs=DT)


def test_worst_dof_counts_per_sample():
    """Two DoFs violating at different times: the excess is the larger of the two per sample."""
    t = GRID
    tr1 = _trajectory(t)
    y = np.column_stack([tr1.y[:, 0], tr1.y[::-1, 0] - 0.1])  # second DoF: 0.1 peak, same window
    z = np.zeros_like(y)
    tr = Trajectory(t=t, s=t / T_END, y=y, dy=z, ddy=z)
    assert get("limit_violation_integrated").fn(_cell(tr))["pos"] == pytest.approx(I_POS)


def test_slack_breaches_and_failures_come_from_the_cell_info():
    info = {
        "max_slack": [[0.01, 0.02], [0.0, -0.3], [0.1, 0.05]],  # (3 orders, 2 DoFs)
        "hard_limit_breaches": {"pos": 0, "vel": 4, "acc": 7, "any": 9},
        "solver_failures": 3,
    }
    cell = _cell(_trajectory(GRID), info=info)
    assert get("max_slack").fn(cell) == pytest.approx(
        {"pos": 0.02, "vel": 0.3, "acc": 0.1, "max": 0.3}
    )
    assert get("hard_limit_breaches").fn(cell) == {"pos": 0.0, "vel": 4.0, "acc": 7.0, "any": 9.0}
    assert get("solver_failures").fn(cell) == 3.0


NAMES = [
    "limit_violation_soft",
    "limit_violation_hard",
    "time_outside_soft_limits",
    "limit_violation_integrated",
    "max_slack",
    "hard_limit_breaches",
    "solver_failures",
]


@pytest.mark.parametrize("name", NAMES)
def test_cells_without_limits_are_not_applicable(name):
    with pytest.raises(NotApplicable, match="no kinematic limits"):
        get(name).fn(_cell(_trajectory(GRID), limits=None))
    rows = evaluate(_cell(_trajectory(GRID), limits=None), [name])
    assert rows and all(v == "n/a" and "no kinematic limits" in note for _, v, note in rows)


@pytest.mark.parametrize("name", ["max_slack", "hard_limit_breaches", "solver_failures"])
def test_solver_statistics_missing_from_info_are_not_applicable(name):
    with pytest.raises(NotApplicable, match=r"\(cell\.info\)"):
        get(name).fn(_cell(_trajectory(GRID)))


@pytest.mark.parametrize("name", NAMES)
def test_registered_with_m14_description_and_units(name):
    m = get(name)
    assert name in metrics.available()
    assert m.description.startswith("M14") and m.units
