"""VMP: GMP plus a 5th-order polynomial re-solved every step with the continuity rule.

See docs/method.md §6.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest
from dmpbench.variants import CONVERGE, Demo, State, Trajectory, UnsupportedFeature
from dmpbench.variants.core.canonical import CanonicalSystem
from dmpbench.variants.core.gmp import GMP
from dmpbench.variants.vmp.primitive import VMP, poly_basis

from dmpbench import variants
from tests._demo_shapes import time_normalized_rmse

DT = 0.004  # Figs. 3-4
T_F = 6.0
Y0 = np.zeros(2)
BOX = np.array([0.9, 0.0])
BOX_MOVE = np.array([0.25, 0.10])
OBSTACLE = np.array([[0.40, 0.40], [0.60, 0.40]])
OBSTACLE_MOVE = np.array([0.15, 0.20])
TARGET_VIAS = np.array([[0.0, 0.24], [0.0, 0.12]])


def literal_A(
    gmp: GMP,
    s1: float,
    left: tuple[np.ndarray, np.ndarray, np.ndarray],
    s2: float,
    right: tuple[np.ndarray, np.ndarray, np.ndarray],
    sdot: float,
) -> np.ndarray:
    """docs/method.md §6 literally: the 6x6 time-domain system in the monomial basis (s'' = 0)."""
    rows, rhs = [], []
    for s, (y, dy, ddy) in ((s1, left), (s2, right)):
        P = poly_basis(s)
        f, df, ddf = gmp.evaluate(s, sdot, 0.0)
        rows += [P[0], P[1] * sdot, P[2] * sdot**2]
        rhs += [y - f, dy - df, ddy - ddf]
    return np.linalg.solve(np.array(rows), np.array(rhs))


@dataclass
class Run:
    states: list[State]
    event_steps: list[int] = field(default_factory=list)
    via_errors: dict[tuple[float, float], float] = field(default_factory=dict)
    goal: np.ndarray = field(default_factory=lambda: BOX.copy())

    @property
    def traj(self) -> Trajectory:
        return Trajectory.from_states(self.states)


def run_fig34(model: VMP) -> Run:
    """The Figs. 3-4 event sequence, recording via-point errors at their phase.

    The sequence is that of docs/method-scenarios.md §3.

    Before every step, the via-point that ends the segment being executed is
    checked against the reference at its assigned phase (the current ``A``).
    """
    g = BOX.copy()
    obstacle = OBSTACLE.copy()
    run = Run([model.start(Y0, g, T_F)])
    model.set_via_points("obstacle", obstacle)
    model.set_via_points("target", g + TARGET_VIAS)
    moved_obstacle = moved_box = False
    k = 0
    while not CONVERGE.done(run.states[-1], g, T_F):
        t = k * DT
        if not moved_obstacle and t > 0.3 * T_F:
            moved_obstacle = True
            obstacle = obstacle + OBSTACLE_MOVE
            model.set_via_points("obstacle", obstacle)
            run.event_steps.append(k)
        if not moved_box and t > 0.5 * T_F:
            moved_box = True
            g = g + BOX_MOVE
            model.set_goal(g)
            model.set_via_points("target", g + TARGET_VIAS)
            run.event_steps.append(k)
        run.states.append(model.step(DT))
        k += 1
        points = {"obstacle": obstacle, "target": g + TARGET_VIAS}
        s = model.state.s
        _, s2 = model.segment
        for name, phases in model.via_point_phases.items():
            for ph, p in zip(phases, points[name], strict=True):
                if ph == s2 and ph > s:
                    err = float(np.linalg.norm(model.reference(ph)[0] - p))
                    key = (float(p[0]), float(p[1]))
                    run.via_errors[key] = max(run.via_errors.get(key, 0.0), err)
    run.goal = g
    return run


@pytest.fixture(scope="module")
def vmp_vp(demo_vp) -> VMP:
    return VMP().fit(demo_vp)


@pytest.fixture(scope="module")
def fig34(demo_vp) -> tuple[VMP, Run]:
    model = VMP().fit(demo_vp)
    return model, run_fig34(model)


# --------------------------------------------------------------------------- basics
def test_registered_with_capabilities() -> None:
    m = variants.create("vmp")
    assert isinstance(m, VMP) and (m.name, m.label) == ("vmp", "VMP")
    assert m.capabilities == frozenset({"online_goal", "via_points"})
    assert m.stopping is CONVERGE


def test_bad_parameters_raise() -> None:
    with pytest.raises(ValueError, match="n_search"):
        VMP(n_search=1)
    with pytest.raises(ValueError, match="min_gap"):
        VMP(min_gap=0.0)
    with pytest.raises(ValueError, match="gain"):
        VMP(d1=-1.0)


def test_reverse_is_unsupported(vmp_vp, demo_vp) -> None:
    vmp_vp.start(Y0, BOX, T_F)
    with pytest.raises(UnsupportedFeature):
        vmp_vp.reverse()


# --------------------------------------------------------------------------- the model
def test_init_solves_the_spec_6x6_system(vmp_vp, demo_vp) -> None:
    """At start A joins (0, y0, 0, 0) and (1, g, 0, 0); equal to the literal monomial solve."""
    g = np.array([1.0, 0.2])
    vmp_vp.start(Y0, g, T_F)
    z = np.zeros(2)
    A = literal_A(vmp_vp.gmp_, 0.0, (Y0, z, z), 1.0, (g, z, z), 1.0 / T_F)
    np.testing.assert_allclose(vmp_vp.A, A, atol=1e-10)
    y, dy, ddy = vmp_vp.reference(0.0)
    np.testing.assert_allclose(y, Y0, atol=1e-14)
    np.testing.assert_allclose([dy, ddy], 0.0, atol=1e-13)
    y1, dy1, ddy1 = vmp_vp.reference(1.0)
    np.testing.assert_allclose(y1, g, atol=1e-13)
    np.testing.assert_allclose([dy1, ddy1], 0.0, atol=1e-12)


def test_continuity_rule_resolve_after_goal_change(vmp_vp, demo_vp) -> None:
    """Left end = the current point of the old reference; equals the literal 6x6 solve."""
    sd = 1.0 / T_F
    vmp_vp.start(Y0, BOX, T_F)
    for _ in range(300):
        vmp_vp.step(DT)
    s = vmp_vp.state.s
    old = vmp_vp.reference(s, sd, 0.0)
    g = BOX + BOX_MOVE
    vmp_vp.set_goal(g)
    vmp_vp.step(DT)
    s1, s2 = vmp_vp.segment
    assert (s1, s2) == (pytest.approx(s, abs=1e-15), 1.0)
    z = np.zeros(2)
    A = literal_A(vmp_vp.gmp_, s, old, 1.0, (g, z, z), sd)
    np.testing.assert_allclose(vmp_vp.A, A, rtol=1e-8, atol=1e-9)


def test_state_is_the_reference_kinematically(vmp_vp) -> None:
    """No transformation system: (y, y', y'') = reference at the canonical system's (s, s', s'')."""
    vmp_vp.start(Y0, BOX, T_F)
    phase = CanonicalSystem(30.0, 100.0, 2000.0)
    phase.reset(T_F)
    for _ in range(int(1.1 * T_F / DT)):
        st = vmp_vp.step(DT)
        phase.step(DT)
        assert st.s == pytest.approx(phase.s, abs=1e-14)
        ref = vmp_vp.reference(st.s, phase.sdot, phase.sddot)
        for a, b in zip((st.y, st.dy, st.ddy), ref, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)


def test_reproduces_demo_at_its_endpoints_3d(demo_3d) -> None:
    m = VMP().fit(demo_3d)
    T = demo_3d.duration
    tr = m.rollout(demo_3d.y0, demo_3d.goal, T, 0.005)
    assert np.linalg.norm(tr.y[-1] - demo_3d.goal) < 1e-3
    assert np.all(time_normalized_rmse(tr, demo_3d, T) <= 0.01)


def test_vp_demo_deviates_only_by_the_boundary_correction(vmp_vp, demo_vp) -> None:
    """At the vp demo's endpoints VMP = f_p + the quintic zeroing f_p's end velocity/acceleration.

    The vp GMP starts with s-acceleration f_p''(0) = (1.94, 0.78) (the demo
    accelerates sharply within its first 4 % of phase), so VMP's zero-
    acceleration start condition bends the path by a few percent of its range
    (docs/method.md §6 as written; f_p itself reproduces the demo within 0.05 %).
    """
    tr = vmp_vp.rollout(demo_vp.y0, demo_vp.goal, T_F, DT)
    fp = vmp_vp.gmp_.position(tr.s)
    z = np.zeros(2)
    left = (demo_vp.y0, z, z)
    right = (demo_vp.goal, z, z)
    A = literal_A(vmp_vp.gmp_, 0.0, left, 1.0, right, 1.0 / T_F)
    poly = np.array([poly_basis(s)[0] @ A for s in tr.s])
    np.testing.assert_allclose(tr.y, fp + poly, atol=1e-9)
    fp_demo = vmp_vp.gmp_.position(demo_vp.phase)
    assert np.all(np.sqrt(np.mean((fp_demo - demo_vp.y) ** 2, 0)) / np.ptp(demo_vp.y, 0) < 1e-3)
    assert np.linalg.norm(tr.y[-1] - demo_vp.goal) < 1e-6


def test_static_via_points_reproduce_the_original_vmp(demo_vp) -> None:
    """[P]: re-solving from the current point to the same next via-point yields the same A.

    Up to the first via-point the continuity rule gives exactly the original
    via-to-via segment (``continuity=False``).  After a via-point is crossed,
    the next segment starts from the previous polynomial one step past it, so
    the two only agree to within the discretization (not asserted here).
    """
    paths, phases = [], None
    for continuity in (True, False):
        m = VMP(continuity=continuity).fit(demo_vp)
        m.start(Y0, BOX, T_F)
        m.set_via_points("obstacle", OBSTACLE)
        states = [m.step(DT) for _ in range(int(T_F / DT))]
        phases = m.via_point_phases["obstacle"]
        paths.append((np.array([st.s for st in states]), np.array([st.y for st in states])))
    (s, a), (_, b) = paths
    before = s <= phases[0]
    assert before.sum() > 100
    np.testing.assert_allclose(a[before], b[before], rtol=1e-9, atol=1e-12)


# --------------------------------------------------------------------------- via-points
def test_forward_phase_search_against_classically_scaled_demo(vmp_vp) -> None:
    vmp_vp.start(Y0, BOX, T_F)
    for _ in range(100):
        vmp_vp.step(DT)
    s_now = vmp_vp.state.s
    pts = np.array([[0.4, 0.4], [0.6, 0.4], [0.9, 0.24], [0.9, 0.12]])
    vmp_vp.set_via_points("all", pts)
    vmp_vp.step(DT)
    phases = vmp_vp.via_point_phases["all"]
    # independent: K_s = diag((g - y0)/(f_p(1) - f_p(0))), 60 samples from the previous phase to 1
    gmp = vmp_vp.gmp_
    f0, f1 = gmp.position(0.0), gmp.position(1.0)
    expected, lo = [], s_now
    for p in pts:
        grid = np.linspace(lo, 1.0, 60)
        path = (gmp.position(grid) - f0) * ((BOX - Y0) / (f1 - f0)) + Y0
        lo = grid[np.argmin(np.linalg.norm(path - p, axis=1))]
        expected.append(lo)
    np.testing.assert_array_equal(phases, expected)
    assert s_now <= phases[0] and np.all(np.diff(phases) >= 0) and phases[-1] <= 1.0


def test_passes_every_active_via_point_at_its_phase(fig34) -> None:
    _, run = fig34
    final = [tuple(p) for p in OBSTACLE + OBSTACLE_MOVE] + [
        tuple(p) for p in BOX + BOX_MOVE + TARGET_VIAS
    ]
    for p in final:
        assert p in run.via_errors, f"via-point {p} was never the segment's end"
    assert max(run.via_errors.values()) < 1e-6
    # and the executed path goes through them (to within one step of motion)
    tr = run.traj
    step = np.linalg.norm(np.diff(tr.y, axis=0), axis=1).max()
    for p in final:
        assert np.linalg.norm(tr.y - np.array(p), axis=1).min() < step


def test_reaches_the_moved_goal_and_stops_by_convergence(fig34) -> None:
    _, run = fig34
    last = run.states[-1]
    assert last.t >= T_F + 0.05 and last.t < 1.4 * T_F
    assert np.linalg.norm(last.y - run.goal) < 1e-3 and np.linalg.norm(last.dy) < 5e-3


def _taylor_residual(tr: Trajectory) -> np.ndarray:
    """|y_{k+1} - y_k - dt y'_k| / (dt^2 max(|y''_k|, |y''_{k+1}|) + 1e-12)."""
    dt = np.diff(tr.t)[:, None]
    res = np.linalg.norm(tr.y[1:] - tr.y[:-1] - dt[:, :1] * tr.dy[:-1], axis=1)
    acc = np.maximum(np.linalg.norm(tr.ddy[1:], axis=1), np.linalg.norm(tr.ddy[:-1], axis=1))
    return res / (dt[:, 0] ** 2 * acc + 1e-12)


def test_position_continuous_when_via_points_and_target_move(fig34, demo_vp) -> None:
    """Across both events the motion is explained by y' dt + O(y'' dt^2): no jump.

    Without the continuity rule (original VMP, segments between via-points) the
    same events make the position jump.
    """
    _, run = fig34
    ratio = _taylor_residual(run.traj)
    assert len(run.event_steps) == 2
    for k in run.event_steps:
        assert np.all(ratio[k : k + 3] < 1.0), ratio[k : k + 3]
    jumpy = run_fig34(VMP(continuity=False).fit(demo_vp)).traj
    jumps = np.linalg.norm(np.diff(jumpy.y, axis=0), axis=1)
    speed = np.linalg.norm(jumpy.dy, axis=1)
    assert np.max(jumps - DT * speed[:-1]) > 10 * DT * speed.max()


def test_group_removal_just_deletes(vmp_vp) -> None:
    vmp_vp.start(Y0, BOX, T_F)
    base = [vmp_vp.step(DT).y for _ in range(50)]
    vmp_vp.start(Y0, BOX, T_F)
    vmp_vp.set_via_points("obstacle", OBSTACLE)
    for _ in range(10):
        vmp_vp.step(DT)
    vmp_vp.clear_via_points("obstacle")
    vmp_vp.step(DT)
    assert vmp_vp.via_point_phases == {}
    assert vmp_vp.segment[1] == 1.0  # the segment ends at the goal again
    assert not np.allclose(vmp_vp.state.y, base[10])  # the executed part is not undone


def test_explicit_phases_are_used(vmp_vp) -> None:
    vmp_vp.start(Y0, BOX, T_F)
    vmp_vp.set_via_points("v", [[0.5, 0.45]], phases=[0.5])
    vmp_vp.step(DT)
    np.testing.assert_array_equal(vmp_vp.via_point_phases["v"], [0.5])
    np.testing.assert_allclose(vmp_vp.reference(0.5)[0], [0.5, 0.45], atol=1e-12)


def test_online_goal_without_via_points(demo_vp) -> None:
    m = VMP().fit(demo_vp)
    m.start(Y0, BOX, T_F)
    g2 = BOX + BOX_MOVE
    states = []
    for k in range(int(1.2 * T_F / DT)):
        if k == 500:
            m.set_goal(g2)
        states.append(m.step(DT))
    assert np.linalg.norm(states[-1].y - g2) < 1e-6
    ratio = _taylor_residual(Trajectory.from_states(states))
    assert np.all(ratio[498:503] < 1.0)


def test_one_dof(demo_1d: Demo) -> None:
    m = VMP().fit(demo_1d)
    tr = m.rollout(demo_1d.y0, demo_1d.goal + 0.1, demo_1d.duration, 0.005)
    assert abs(tr.y[-1, 0] - (demo_1d.goal[0] + 0.1)) < 1e-3
