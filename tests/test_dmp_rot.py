"""DMP-rot: classical DMP with ``K_s = (||x||/||x_d||) R``, R the minimum rotation.

See docs/method.md §3.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import UnsupportedFeature
from dmpbench.variants.classical.dmp_rot import DMPRot
from dmpbench.variants.core.gating import LinearGating
from dmpbench.variants.core.kernels import GaussianBasis
from dmpbench.variants.core.scaling import RotationScaling

from dmpbench import variants
from tests._demo_shapes import (
    close_endpoint_demo,
    signed_volume,
    time_normalized_rmse,
    twisted_demo,
)

DT = 0.005


@pytest.fixture(scope="module")
def rot3d(demo_3d):
    return DMPRot().fit(demo_3d)


def test_registered_with_classical_defaults() -> None:
    m = variants.create("dmp_rot")
    assert isinstance(m, DMPRot)
    assert (m.name, m.label) == ("dmp_rot", "DMP-rot")
    assert m.capabilities == frozenset({"online_goal"})
    assert m.K == 400.0 and m.D == pytest.approx(2 * np.sqrt(410.0))
    assert isinstance(m.basis, GaussianBasis) and m.basis.n_kernels == 25 and m.basis.width == 1.0
    assert isinstance(m.gate, LinearGating) and m.gate.u_end == 0.005
    assert isinstance(m.spatial_scaling, RotationScaling) and m.formulation == "classical"
    assert m.get_params()["scaling"] == "rot"


def test_reproduces_demo_at_its_endpoints(rot3d, demo_3d) -> None:
    tr = rot3d.rollout(demo_3d.y0, demo_3d.goal, demo_3d.duration, DT)
    np.testing.assert_array_equal(rot3d.Ks_, np.eye(3))
    assert tr.t[-1] == pytest.approx(demo_3d.duration)  # fixed-duration rollout, no tail
    assert np.all(time_normalized_rmse(tr, demo_3d, demo_3d.duration) <= 0.01)


def test_rollout_is_a_rotated_scaled_copy(rot3d, demo_3d) -> None:
    """K_s x_d = x makes the classical system's solution exactly y0 + K_s (z - y_d0)."""
    T = demo_3d.duration
    z = rot3d.rollout(demo_3d.y0, demo_3d.goal, T, DT)
    y0 = demo_3d.y0 + np.array([0.1, -0.2, 0.05])
    g = demo_3d.goal + np.array([-1.2, 0.6, -0.3])
    tr = rot3d.rollout(y0, g, T, DT)
    Ks = rot3d.Ks_
    ratio = np.linalg.norm(g - y0) / np.linalg.norm(demo_3d.goal - demo_3d.y0)
    R = Ks / ratio
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(tr.y, y0 + (z.y - demo_3d.y0) @ Ks.T, atol=1e-10)
    np.testing.assert_allclose(tr.dy, z.dy @ Ks.T, atol=1e-9)


def test_no_overscaling_when_one_axis_barely_moves(demo_3d) -> None:
    """Fig. 1a in 3-D: z starts/ends 1e-4 apart; classical K_s,z ~ 1e3 blows up, rot does not."""
    demo = close_endpoint_demo(demo_3d, axis=2, gap=1e-4)
    g = demo.goal + np.array([0.0, 0.0, 0.1])
    T = demo.duration
    amplitude = np.abs(demo.y - demo.y0).max()
    classical = variants.create("dmp").fit(demo).rollout(demo.y0, g, T, DT)
    rot = DMPRot().fit(demo).rollout(demo.y0, g, T, DT)
    assert np.abs(classical.y - demo.y0).max() > 100 * amplitude
    assert np.abs(rot.y - demo.y0).max() < 1.5 * amplitude
    assert np.linalg.norm(rot.y[-1] - g) < 1e-3


def test_goal_equal_to_start_gives_the_formulations_zero_scaling(rot3d, demo_3d) -> None:
    """g = y0: K_s = (0/||x_d||) R = 0 for any R, so the forcing vanishes and y stays at y0.

    This is the continuous limit of the scaling as g -> y0 (no direction is needed)."""
    traj = rot3d.rollout(demo_3d.y0, demo_3d.y0, demo_3d.duration, DT)
    assert np.abs(traj.y - demo_3d.y0).max() == 0.0
    near = rot3d.rollout(demo_3d.y0, demo_3d.y0 + 1e-9, demo_3d.duration, DT)
    assert np.abs(near.y - demo_3d.y0).max() < 1e-6


def test_antiparallel_target_is_rotated_not_mirrored() -> None:
    """g - y0 = -(g_d - y_d0): classical mirrors (K_s = -I, det < 0), rot turns the path by 180°."""
    demo = twisted_demo()
    T = demo.duration
    g = demo.y0 - (demo.goal - demo.y0)
    rot = DMPRot().fit(demo)
    classical = variants.create("dmp").fit(demo)
    v_demo = signed_volume(rot.rollout(demo.y0, demo.goal, T, DT), T)
    tr_rot = rot.rollout(demo.y0, g, T, DT)
    tr_cls = classical.rollout(demo.y0, g, T, DT)
    assert abs(v_demo) > 1e-4
    np.testing.assert_allclose(classical.Ks_, -np.eye(3), atol=1e-12)
    assert np.linalg.det(rot.Ks_) == pytest.approx(1.0, abs=1e-12)
    assert np.sign(signed_volume(tr_rot, T)) == np.sign(v_demo)
    assert np.sign(signed_volume(tr_cls, T)) == -np.sign(v_demo)
    assert np.linalg.norm(tr_rot.y[-1] - g) < 1e-3


def test_mirrored_axis_keeps_handedness() -> None:
    """Fig. 2(c)-like target reversing x: classical flips the path's handedness, rot keeps it."""
    demo = twisted_demo()
    T = demo.duration
    g = demo.goal * np.array([-1.0, 1.0, 1.0]) + np.array([0.0, 0.3, 0.2])
    v_demo = signed_volume(DMPRot().fit(demo).rollout(demo.y0, demo.goal, T, DT), T)
    for name, same_sign in (("dmp", False), ("dmp_rot", True)):
        tr = variants.create(name).fit(demo).rollout(demo.y0, g, T, DT)
        assert bool(np.sign(signed_volume(tr, T)) == np.sign(v_demo)) is same_sign, name


def test_one_dof_equals_classical(demo_1d) -> None:
    """For n = 1 rot-min is sign · ratio, the classical scaling (mirroring included).

    See docs/method.md §3.
    """
    T = demo_1d.duration
    g = -demo_1d.goal
    rot = DMPRot().fit(demo_1d).rollout(demo_1d.y0, g, T, DT)
    cls = variants.create("dmp").fit(demo_1d).rollout(demo_1d.y0, g, T, DT)
    np.testing.assert_allclose(rot.y, cls.y, atol=1e-12)


def test_two_dof_plane_rotation(demo_vp) -> None:
    """n = 2 uses the plane rotation (our generalization): a rotated, scaled copy of the demo."""
    m = DMPRot().fit(demo_vp)
    T = demo_vp.duration
    z = m.rollout(demo_vp.y0, demo_vp.goal, T, DT)
    g = demo_vp.y0 + np.array([0.2, 0.7])
    tr = m.rollout(demo_vp.y0, g, T, DT)
    ratio = np.linalg.norm(g - demo_vp.y0) / np.linalg.norm(demo_vp.goal - demo_vp.y0)
    R = m.Ks_ / ratio
    np.testing.assert_allclose(R @ R.T, np.eye(2), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(tr.y, demo_vp.y0 + (z.y - demo_vp.y0) @ m.Ks_.T, atol=1e-10)


def test_online_goal_updates_the_rotation(rot3d, demo_3d) -> None:
    rot3d.start(demo_3d.y0, demo_3d.goal, demo_3d.duration)
    rot3d.step(DT)
    g = demo_3d.goal + np.array([0.1, -0.3, 0.3])
    rot3d.set_goal(g)
    rot3d.step(DT)
    np.testing.assert_allclose(rot3d.Ks_ @ (demo_3d.goal - demo_3d.y0), g - demo_3d.y0, atol=1e-14)


def test_unsupported_features_raise(rot3d, demo_3d) -> None:
    rot3d.start(demo_3d.y0, demo_3d.goal, demo_3d.duration)
    with pytest.raises(UnsupportedFeature):
        rot3d.set_via_points("obstacle", [[0.1, 0.2, 0.3]])
    with pytest.raises(UnsupportedFeature):
        rot3d.reverse()


@pytest.mark.parametrize("name", ["dmp_rot", "dmp_bio_plus"])
def test_a_short_demo_vector_still_overscales_by_the_norm_ratio(name: str, demo_close) -> None:
    """The scope of the claim above: when the *whole* demo start-goal vector is short
    (Fig. 1a's demo, 1 DoF, ||x_d|| ~ 1e-4), K_s = (||x|| / ||x_d||) R is as large as the
    classical one, and so is the motion (the README table's Fig. 1a row: O ~ 1e3)."""
    g = demo_close.goal - 0.1
    T = demo_close.duration
    ratio = np.linalg.norm(g - demo_close.y0) / np.linalg.norm(demo_close.goal - demo_close.y0)
    assert ratio > 500
    tr = variants.create(name).fit(demo_close).rollout(demo_close.y0, g, T, DT)
    excursion = np.abs(tr.y - demo_close.y0).max() / np.abs(demo_close.y - demo_close.y0).max()
    assert excursion == pytest.approx(ratio, rel=0.2)
