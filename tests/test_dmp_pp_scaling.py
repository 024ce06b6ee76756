"""DMP++ with a spatial scaling K_s (paper Sec. 4.2, docs/method.md §5.1 end).

Positions enter weight space as ``z <- K_s^-1 (z - y0) + yhat_d0``; ``K_s`` is
fixed at start from the initial goal.  Every scaling must still meet the
endpoint and via-point constraints.

The via-point checks use ``via = 1e-12`` instead of the MATLAB ε = 1e-8: the
RLS leaves a residual of about ``ε / (h^T P h)`` of the innovation, and with
the prior ``P_0`` of docs/method.md §5.6 (``h^T P h`` ~ 1e-6..1e-8 once the state constraints have
accumulated) ε = 1e-8 leaves ~1e-3 at the target via-points for *every*
scaling, including none.  A tight ε isolates what this file tests: that the
constraint values are mapped to weight space correctly for each ``K_s``.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import (
    CONVERGE,
    FIXED_DURATION,
    SIMULATION_TOLERANCES,
    Tolerances,
    Trajectory,
)
from dmpbench.variants.core.scaling import make_scaling

from dmpbench import variants

SCALINGS = ["none", "classical", "rot", "rotodilation"]
DT = 0.004
T_F = 6.0
Y0 = np.zeros(2)
G0 = np.array([0.9, 0.05])  # off the x-axis: the classical K_s needs g_y != y0_y
G1 = G0 + np.array([0.25, 0.10])
OBSTACLE = np.array([[0.40, 0.40], [0.60, 0.40]])
TARGET_VIAS = np.array([[0.0, 0.24], [0.0, 0.12]])
_S = SIMULATION_TOLERANCES
TIGHT_VIA = Tolerances(_S.initial, _S.final, _S.state, via=1e-12)


def run_online(model, demo) -> tuple[Trajectory, dict, np.ndarray, np.ndarray]:
    """vp demo, obstacle + target groups, the target (and its via-points) jump at t > 3 s.

    Returns the trajectory, the worst reference error at each via-point's
    phase seen while it lay ahead, and K_s at start and at the end.
    """
    model.fit(demo)
    states = [model.start(Y0, G0, T_F)]
    Ks_start = model.Ks_.copy()
    model.set_via_points("obstacle", OBSTACLE)
    model.set_via_points("target", G0 + TARGET_VIAS)
    g, moved, k = G0, False, 0
    errors: dict[tuple[str, int], float] = {}
    while not CONVERGE.done(states[-1], g, T_F):
        if not moved and k * DT > 0.5 * T_F:
            moved, g = True, G1
            model.set_goal(g)
            model.set_via_points("target", g + TARGET_VIAS)
        states.append(model.step(DT))
        k += 1
        s = model.state.s
        points = {"obstacle": OBSTACLE, "target": g + TARGET_VIAS}
        for name, phases in model.via_point_phases.items():
            for j, ph in enumerate(phases):
                if ph > s:
                    err = float(np.linalg.norm(model.reference(ph)[0] - points[name][j]))
                    key = (name, j, moved)
                    errors[key] = max(errors.get(key, 0.0), err)
    return Trajectory.from_states(states), errors, Ks_start, model.Ks_.copy()


@pytest.fixture(scope="module", params=SCALINGS)
def online(request, demo_vp):
    model = variants.create("dmp_pp", scaling=request.param, tolerances=TIGHT_VIA)
    return request.param, model, run_online(model, demo_vp)


@pytest.mark.parametrize("scaling", SCALINGS)
def test_meets_the_endpoint_with_default_tolerances(scaling: str, demo_vp) -> None:
    model = variants.create("dmp_pp", scaling=scaling)
    tr, _, _, _ = run_online(model, demo_vp)
    assert np.linalg.norm(model.reference(1.0)[0] - G1) < 1e-4
    assert np.linalg.norm(tr.y[-1] - G1) < 1e-4


def test_scaling_is_fixed_at_start_from_initial_goal(online) -> None:
    name, model, (_, _, Ks_start, Ks_end) = online
    expected = make_scaling(name).matrix(model.gd_ - model.yd0_, G0 - Y0)
    np.testing.assert_allclose(Ks_start, expected, rtol=1e-14)
    np.testing.assert_array_equal(Ks_end, Ks_start)  # unchanged by the goal jump
    if name != "none":
        assert np.abs(Ks_start - np.eye(2)).max() > 0.05  # a real scaling is exercised


def test_meets_the_endpoint(online) -> None:
    _, model, (tr, _, _, _) = online
    assert np.linalg.norm(model.reference(1.0)[0] - G1) < 1e-4
    assert np.linalg.norm(tr.y[-1] - G1) < 1e-4


def test_meets_via_points(online) -> None:
    """Reference at each assigned phase (while ahead), and the executed path at that phase."""
    _, model, (tr, errors, _, _) = online
    assert len(errors) == 7  # 4 via-points ahead before the jump, 3 still ahead after it
    assert max(errors.values()) < 1e-4
    final = {"obstacle": OBSTACLE, "target": G1 + TARGET_VIAS}
    for name, phases in model.via_point_phases.items():
        for ph, p in zip(phases, final[name], strict=True):
            y_at = np.array([np.interp(ph, tr.s, tr.y[:, k]) for k in range(2)])
            assert np.linalg.norm(y_at - p) < 1e-3, (name, ph)


@pytest.mark.parametrize("scaling", ["classical", "rot", "rotodilation"])
def test_reference_mode_is_the_scaled_demo(scaling: str, demo_3d) -> None:
    """Fig. 2 setup: one init batch, y_s ≈ y0 + K_s (f_p - yhat_d0); ends at g."""
    m = variants.create("dmp_pp", scaling=scaling, execution="reference").fit(demo_3d)
    g = demo_3d.goal + np.array([-0.5, 0.6, 0.0])
    tr = m.rollout(demo_3d.y0, g, demo_3d.duration, 0.005, stopping=FIXED_DURATION)
    assert np.linalg.norm(tr.y[0] - demo_3d.y0) < 1e-12
    assert np.linalg.norm(tr.y[-1] - g) < 1e-4
    scaled = demo_3d.y0 + (m.gmp_.position(tr.s) - m.yd0_) @ m.Ks_.T
    assert np.abs(tr.y - scaled).max() < 0.01 * np.ptp(demo_3d.y, axis=0).max()


def test_singular_scaling_is_reported(demo_vp) -> None:
    m = variants.create("dmp_pp", scaling="classical").fit(demo_vp)
    with pytest.raises(ValueError, match="singular"):
        m.start(Y0, np.array([0.9, 0.0]), T_F)  # g_y = y0_y: classical K_s has a zero


@pytest.mark.parametrize("scaling", SCALINGS)
def test_phase_search_measures_task_space_distance(scaling: str, demo_vp) -> None:
    """docs/method.md §5.10: s_l = first argmin ||y_s(s_k) - y_v,l|| on the reference, backwards."""
    model = variants.create("dmp_pp", scaling=scaling).fit(demo_vp)
    model.start(Y0, np.array([0.9, 0.3]), T_F)  # classical K_s = diag(1.0, 6.2): not a rotation
    for _ in range(50):
        model.step(DT)
    points = np.array([[0.35, 0.45], [0.55, 0.40], [0.80, 0.30]])
    s_now = model.state.s
    expected, s_hi = [], 1.0
    for p in points[::-1]:  # brute force on the task-space reference
        grid = np.linspace(s_hi, s_now, model.n_search)
        d = np.linalg.norm(model.reference(grid)[0] - p, axis=1)
        s_hi = float(grid[int(np.argmin(d))])
        expected.append(s_hi)
    model.set_via_points("group", points)
    model.step(DT)
    np.testing.assert_allclose(model.via_point_phases["group"], expected[::-1], rtol=0, atol=1e-12)
