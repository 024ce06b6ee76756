"""DMP++ goal moved late in the motion or after its end (docs/method.md §5.13).

The paper's update replaces the final-position constraint's value; near and after
``s = 1`` the accumulated current-state constraints pin the reference's end, so a
late move is followed only in part (measured before the fix: 0.1 m moved at
0.9, 0.95 and 1.0 of the duration left 9, 31 and 35 mm; after 40 s of holding,
95 mm) and what is followed jolts the acceleration (15-30x the demonstrated peak
on ``vp``).  ``late_goal="retime"`` (the default) re-times the remainder instead;
``late_goal="paper"`` keeps the literal behaviour.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.core.rls import batch_solution
from dmpbench.variants.dmp_pp.primitive import DMPPlusPlus
from hypothesis import given, settings
from hypothesis import strategies as st

DT = 0.004
HOLD = 3.0  # seconds simulated after the move


def _run(
    demo_name: str,
    move_at: float,
    offset: np.ndarray,
    hold: float = HOLD,
    via: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
    **params: object,
) -> tuple[DMPPlusPlus, np.ndarray, np.ndarray, np.ndarray]:
    """Run DMP++ on a demo's own endpoints, moving the goal by ``offset`` at ``move_at * T``.

    Returns the variant, the times, positions and accelerations (from the move on).
    """
    demo = demos.load(demo_name)
    T = float(demo.t[-1] - demo.t[0])
    v = DMPPlusPlus(**params).fit(demo)  # type: ignore[arg-type]
    v.start(demo.y0, demo.goal, T)
    for name, (points, phases) in (via or {}).items():
        v.set_via_points(name, points, phases)
    i_move = round(move_at * T / DT)
    ts, ys, accs = [], [], []
    for i in range(i_move + round(hold / DT)):
        if i == i_move:
            v.set_goal(demo.goal + offset)
        state = v.step(DT)
        if i >= i_move:
            ts.append(state.t)
            ys.append(state.y)
            accs.append(state.ddy)
    return v, np.array(ts), np.array(ys), np.array(accs)


def _peak(acc: np.ndarray) -> float:
    return float(np.linalg.norm(acc, axis=1).max())


def _offset(demo_name: str, size: float = 0.1) -> np.ndarray:
    n = demos.load(demo_name).y.shape[1]
    d = np.ones(n) * np.array([1.0, -0.5, 0.25][:n])
    return size * d / np.linalg.norm(d)


@pytest.fixture(scope="module")
def early_peaks() -> dict[str, float]:
    """Peak acceleration after the same move made early (at 0.1 of the duration)."""
    return {
        name: _peak(_run(name, 0.1, _offset(name), hold=8.0)[3]) for name in ("vp", "comp_scalings")
    }


@pytest.mark.parametrize("name", ["vp", "comp_scalings"])
@pytest.mark.parametrize("move_at", [0.9, 0.95, 1.0, 1.5])
def test_late_move_reaches_goal_with_acceleration_of_an_early_move(
    name: str, move_at: float, early_peaks: dict[str, float]
) -> None:
    offset = _offset(name)
    v, _, ys, accs = _run(name, move_at, offset)
    goal = demos.load(name).goal + offset
    assert np.linalg.norm(ys[-1] - goal) < 1e-6  # measured 1e-8
    assert _peak(accs) < 1.1 * early_peaks[name]  # measured <= 1.03x
    np.testing.assert_allclose(v.goal, goal)


@pytest.mark.parametrize("move_at", [0.95, 1.0, 1.5])
def test_paper_policy_keeps_the_literal_behaviour(move_at: float) -> None:
    """The paper's update alone misses a late move (by millimetres) and jolts the acceleration."""
    offset = _offset("vp")
    _, _, ys, accs = _run("vp", move_at, offset, late_goal="paper")
    _, _, _, early = _run("vp", 0.1, offset, hold=8.0, late_goal="paper")
    miss = np.linalg.norm(ys[-1] - demos.load("vp").goal - offset)
    assert miss > 5e-3  # measured 8.5, 16 and 45 mm
    assert _peak(accs) > 1.5 * _peak(early)


def test_goal_moved_after_holding_40_s_past_the_end() -> None:
    demo = demos.load("comp_scalings")
    T = float(demo.t[-1] - demo.t[0])
    offset = _offset("comp_scalings")
    _, _, ys, _ = _run("comp_scalings", 1.0 + 40.0 / T, offset, hold=T)
    assert np.linalg.norm(ys[-1] - demo.goal - offset) < 1e-6


@pytest.mark.parametrize(
    ("name", "move_at"), [("vp", 0.3), ("comp_scalings", 0.5), ("demo_data1", 0.6)]
)
def test_early_moves_follow_the_paper_exactly(name: str, move_at: float) -> None:
    """A move the paper's update follows is left to it: the two policies compute the same."""
    offset = _offset(name)
    *_, ys_r, acc_r = _run(name, move_at, offset)
    *_, ys_p, acc_p = _run(name, move_at, offset, late_goal="paper")
    np.testing.assert_array_equal(ys_r, ys_p)
    np.testing.assert_array_equal(acc_r, acc_p)


def _count_retimings(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """Record the phase of every re-timing (a spy on ``DMPPlusPlus._retime_remainder``)."""
    calls: list[float] = []
    original = DMPPlusPlus._retime_remainder

    def spy(self: DMPPlusPlus, gw: np.ndarray) -> None:
        calls.append(self.state.s)
        original(self, gw)

    monkeypatch.setattr(DMPPlusPlus, "_retime_remainder", spy)
    return calls


@pytest.mark.parametrize("via_phase", [0.98, 0.999])
def test_an_unchanged_goal_sent_every_cycle_never_retimes(
    via_phase: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A via-point at the end holds the reference's end away from the goal; that is no move.

    Before the fix the end's distance from the goal triggered: with the same goal re-sent
    every cycle from mid-motion, 501 re-timings in 2 s and |y - g| = 4e3 m at 7 s.
    """
    calls = _count_retimings(monkeypatch)
    demo = demos.load("vp")
    runs = {}
    for policy in ("retime", "paper"):
        v = DMPPlusPlus(late_goal=policy).fit(demo)
        v.start(demo.y0, demo.goal, 6.0)
        v.set_via_points("near_end", (demo.goal + [0.0, 0.03])[None], np.array([via_phase]))
        ys = []
        for i in range(2000):
            if i >= 750:
                v.set_goal(demo.goal)
            ys.append(v.step(DT).y)
        runs[policy] = np.array(ys)
    assert calls == []
    np.testing.assert_array_equal(runs["retime"], runs["paper"])


def test_two_late_moves_are_both_reached(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = _count_retimings(monkeypatch)
    demo = demos.load("comp_scalings")
    T = float(demo.t[-1] - demo.t[0])
    v = DMPPlusPlus().fit(demo)
    v.start(demo.y0, demo.goal, T)
    first, second = demo.goal + _offset("comp_scalings"), demo.goal - _offset("comp_scalings")
    for i in range(round((T + 6.0) / DT)):
        if i == round(0.95 * T / DT):
            v.set_goal(first)
        if i == round((T + 2.0) / DT):
            assert np.linalg.norm(v.state.y - first) < 1e-6
            v.set_goal(second)
        state = v.step(DT)
    assert len(calls) == 2
    assert np.linalg.norm(state.y - second) < 1e-6


def test_a_retimed_remainder_is_never_shorter_than_the_canonical_system_accepts() -> None:
    """0.1 of a 0.3 s motion is 30 ms, where the phase tail would overshoot 1 by 25 %."""
    demo = demos.load("demo_data1")
    v = DMPPlusPlus().fit(demo)
    v.start(demo.y0, demo.goal, 0.3)
    phases = []
    for i in range(round(1.5 / DT)):
        if i == round(0.5 / DT):
            v.set_goal(demo.goal + 0.01)
        phases.append(v.step(DT).s)
    assert v._retimed
    assert max(phases) <= 1.0 + 0.05  # MAX_PHASE_OVERSHOOT
    assert np.linalg.norm(v.state.y - demo.goal - 0.01) < 1e-6


def test_goal_moving_continuously_past_the_end_is_followed(early_peaks: dict[str, float]) -> None:
    """A target moving at 5 cm/s from 0.7 to 1.3 of the duration: reached, few re-timings."""
    demo = demos.load("vp")
    T = float(demo.t[-1] - demo.t[0])
    velocity = np.array([0.05, 0.0])
    results = {}
    for policy in ("retime", "paper"):
        v = DMPPlusPlus(late_goal=policy).fit(demo)
        v.start(demo.y0, demo.goal, T)
        phases, retimings, acc = [], 0, []
        for i in range(round((T + 4.0) / DT)):
            t = i * DT
            if 0.7 * T <= t <= 1.3 * T:
                v.set_goal(demo.goal + velocity * (t - 0.7 * T))
            before = v.state.s
            state = v.step(DT)
            retimings += state.s < before - 0.5  # the phase restarts at a re-timing
            acc.append(state.ddy)
            phases.append(state.s)
        miss = np.linalg.norm(state.y - demo.goal - velocity * 0.6 * T)
        results[policy] = (miss, retimings, _peak(np.array(acc)))
    miss, retimings, peak = results["retime"]
    assert miss < 1e-6 and 1 <= retimings <= 10  # measured 2e-9 and 3
    # measured 1.19x the early move (the paper's updates may raise the peak by up to
    # ACCELERATION_MARGIN - 1 = 0.5 a_ref before a re-timing) and 1/11 of the paper's
    assert peak < 1.5 * early_peaks["vp"] and peak < results["paper"][2] / 5
    assert results["paper"][0] > 1e-2  # measured 32 mm


def test_via_points_not_yet_passed_are_kept_across_a_retiming() -> None:
    demo = demos.load("comp_scalings")
    n = demo.y.shape[0]
    past = demo.y[[n // 4]]
    future = demo.y[[int(0.97 * n)]] + np.array([0.0, 0.005, 0.0])
    offset = _offset("comp_scalings", 0.05)
    via = {"past": (past, np.array([0.25])), "future": (future, np.array([0.97]))}
    v, _, ys, _ = _run("comp_scalings", 0.93, offset, via=via)
    assert set(v.via_point_groups) == {"past", "future"}
    assert v.via_point_phases["past"].size == 0  # passed before the move: dropped
    assert v.via_point_phases["future"] == pytest.approx([(0.97 - 0.93) / 0.07], abs=0.01)
    assert np.min(np.linalg.norm(ys - future, axis=1)) < 2e-3  # soft (ε_v), as early groups
    assert np.linalg.norm(ys[-1] - demo.goal - offset) < 1e-6
    v.clear_via_points("past")  # an emptied group is removed without a batch
    v.clear_via_points("future")
    v.step(DT)
    assert v.via_point_groups == ()


def test_recursive_weights_equal_the_batch_solution_after_a_retiming() -> None:
    """Theorem 2 holds for the re-timed execution, from its own prior (W_r, P_0)."""
    offset = _offset("vp")
    v, *_ = _run("vp", 1.0, offset, hold=0.5, record_constraints=True)
    W_r, P0 = v.constraint_prior
    Wb = batch_solution(W_r, P0, *v.active_constraints())
    assert np.abs(v.weights - Wb).max() <= 1e-6 * np.abs(Wb).max()


def test_reverse_after_a_retiming_is_refused_and_paper_policy_reverses() -> None:
    offset = _offset("vp")
    v, *_ = _run("vp", 1.0, offset, hold=0.5)
    with pytest.raises(RuntimeError, match="re-timed late goal move"):
        v.reverse()
    w, *_ = _run("vp", 1.0, offset, hold=0.5, late_goal="paper")
    w.reverse()
    assert w.step(DT).s < 1.0


def test_warm_start_after_a_retiming_uses_the_whole_motion() -> None:
    demo = demos.load("vp")
    T = float(demo.t[-1] - demo.t[0])
    v, *_ = _run("vp", 1.0, _offset("vp"), hold=0.5, warm_start=True)
    whole = v._W_whole
    assert whole is not None
    v.start(demo.y0, demo.goal, T)
    assert v.constraint_prior[0] == pytest.approx(whole)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"late_goal": "later"}, "late_goal must be 'retime' or 'paper'"),
        ({"late_goal_tol": 0.0}, "late_goal_tol must be a finite number > 0"),
        ({"late_goal_tol": float("nan")}, "late_goal_tol must be a finite number > 0"),
    ],
)
def test_bad_late_goal_parameters_are_refused(params: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        DMPPlusPlus(**params)  # type: ignore[arg-type]


@settings(max_examples=6, deadline=None)
@given(
    move_at=st.floats(0.85, 1.6),
    angle=st.floats(0.0, 2 * np.pi),
    size=st.floats(0.01, 0.15),
)
def test_any_late_move_is_reached_within_the_demonstrated_acceleration(
    move_at: float, angle: float, size: float
) -> None:
    demo = demos.load("vp")
    offset = size * np.array([np.cos(angle), np.sin(angle)])
    v, _, ys, accs = _run("vp", move_at, offset)
    # within late_goal_tol (1e-4): a move the paper's update follows to that accuracy is
    # left to it
    assert np.linalg.norm(ys[-1] - demo.goal - offset) < 1e-4
    assert _peak(accs) <= 1.15 * v._a_ref  # measured up to 1.07x


@pytest.mark.parametrize("kind", ["identity", "rotation", "diagonal", "full"])
def test_compiled_task_norms_equal_numpy(kind: str) -> None:
    """The prediction's ``||K_s v||`` and peak row norms (compiled) equal numpy's."""
    from dmpbench.variants.compiled.late_goal import peak_rows, task_norm

    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Ks = {
        "identity": np.eye(3),
        "rotation": 1.7 * q,
        "diagonal": np.diag([0.5, 2.0, -1.5]),
        "full": rng.normal(size=(3, 3)),
    }[kind]
    KsT = np.ascontiguousarray(Ks.T)
    identity = kind == "identity"
    for _ in range(5):
        v = rng.normal(size=3)
        assert task_norm(v, KsT, identity) == pytest.approx(np.linalg.norm(Ks @ v), rel=1e-12)
    A = rng.normal(size=(7, 3))
    peak = np.linalg.norm(A @ Ks.T, axis=1).max()
    assert peak_rows(A, KsT, identity) == pytest.approx(peak, rel=1e-12)
    assert peak_rows(A[:0], KsT, identity) == 0.0


#: Largest distance (m) the churn test lets the motion leave the bounding box of its start,
#: goals and via-points (docs/method.md §5.13, "Long executions under churn").
CHURN_MARGIN = 0.25


@pytest.mark.filterwarnings("ignore::dmpbench.variants.dmp_pp.primitive.ViaPointsLeftOut")
def test_long_execution_under_goal_and_via_point_churn_stays_near_its_targets() -> None:
    """10^5 cycles of one 400 s execution; goal and via-point groups churned within 1.5 m.

    Every goal move re-times the remainder (about 2000 times here).  Before the re-timing's
    prior was the un-adapted one, it inherited the adapted weights, so every goal and
    via-point ever set stayed in the reference after its removal: measured 48 m
    (one-point groups) with this churn.
    """
    rng = np.random.default_rng(3)
    v = DMPPlusPlus().fit(demos.load("vp"))
    start = np.zeros(2)
    v.start(start, [0.5, 0.5], 400.0)
    targets = [start]
    y_min, y_max = np.full(2, np.inf), np.full(2, -np.inf)
    for _ in range(100_000):
        if rng.random() < 0.02:
            goal = rng.uniform(-0.5, 1.0, 2)
            v.set_goal(goal)
            targets.append(goal)
        if rng.random() < 0.02:
            points = rng.uniform(-0.5, 1.0, (int(rng.integers(1, 4)), 2))
            v.set_via_points("ab"[int(rng.integers(2))], points)
            targets.extend(points)
        y = v.step(DT).y
        y_min, y_max = np.minimum(y_min, y), np.maximum(y_max, y)
    hull = np.array(targets)
    assert v._retimed
    assert np.all(y_min >= hull.min(axis=0) - CHURN_MARGIN), (y_min, hull.min(axis=0))
    assert np.all(y_max <= hull.max(axis=0) + CHURN_MARGIN), (y_max, hull.max(axis=0))
