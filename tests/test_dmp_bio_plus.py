"""DMP-bio+: bio-inspired DMP, mollifier kernels, linear gating, roto-dilatation.

See docs/method.md §4.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import UnsupportedFeature
from dmpbench.variants.classical.dmp_bio_plus import DMPBioPlus
from dmpbench.variants.core.gating import ExponentialGating, LinearGating
from dmpbench.variants.core.kernels import GaussianBasis, MollifierBasis, least_squares_weights
from dmpbench.variants.core.scaling import RotoDilatation

from dmpbench import variants
from tests._demo_shapes import (
    close_endpoint_demo,
    signed_volume,
    time_normalized_rmse,
    twisted_demo,
)

DT = 0.005


@pytest.fixture(scope="module")
def bio3d(demo_3d):
    return DMPBioPlus().fit(demo_3d)


def test_registered_with_spec_defaults() -> None:
    m = variants.create("dmp_bio_plus")
    assert isinstance(m, DMPBioPlus)
    assert (m.name, m.label) == ("dmp_bio_plus", "DMP-bio+")
    assert m.formulation == "bio" and m.K == 400.0 and m.D == pytest.approx(2 * np.sqrt(410.0))
    assert isinstance(m.basis, MollifierBasis) and m.basis.n_kernels == 25
    assert isinstance(m.spatial_scaling, RotoDilatation)
    assert isinstance(m.gate, LinearGating)
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(m.gate(s), 1 - 0.995 * s, rtol=1e-15)  # u = max(0, 1 - 0.995 s)
    assert m.get_params()["kernels"] == "mollifier"


def test_plain_bio_is_a_constructor_option(demo_3d) -> None:
    """[M]'s DMP_bio: Gaussian kernels (a_h = 1) and exponential gating exp(ln(0.005) s)."""
    m = variants.create("dmp_bio_plus", kernels="gaussian", gating="exponential")
    assert isinstance(m.basis, GaussianBasis) and m.basis.width == 1.0
    assert isinstance(m.gate, ExponentialGating)
    assert m.gate(1.0) == pytest.approx(0.005, rel=1e-12)
    m.fit(demo_3d)
    tr = m.rollout(demo_3d.y0, demo_3d.goal, demo_3d.duration, DT)
    assert np.all(time_normalized_rmse(tr, demo_3d, demo_3d.duration) <= 0.01)


def test_bad_kernel_name_raises() -> None:
    with pytest.raises(ValueError, match="kernels"):
        DMPBioPlus(kernels="triangular")


def test_weights_fit_the_bio_forcing_target(bio3d, demo_3d) -> None:
    """F_d = (tau^2 y'' + D tau y' - K (g_d - y) + K (g_d - y_d0) u) / (K u), LS on mollifiers."""
    d, K, D, tau = demo_3d, bio3d.K, bio3d.D, demo_3d.duration
    u = (1 - 0.995 * d.phase)[:, None]
    F = (tau**2 * d.ddy + D * tau * d.dy - K * (d.goal - d.y) + K * (d.goal - d.y0) * u) / (K * u)
    W = least_squares_weights(MollifierBasis(25).values(d.phase), F)
    np.testing.assert_allclose(bio3d.W_, W, rtol=1e-9, atol=1e-12)


def test_initial_acceleration_follows_the_bio_system(bio3d, demo_3d) -> None:
    """tau^2 y''(0) = K (g - y0) - K (g - y0) u(0) + K M W^T phi(0) u(0), y'(0) = 0, u(0) = 1."""
    y0 = demo_3d.y0
    g = demo_3d.goal + np.array([-0.4, -0.2, 0.0])
    T = demo_3d.duration
    st = bio3d.start(y0, g, T)
    M = RotoDilatation().matrix(demo_3d.goal - demo_3d.y0, g - y0)
    np.testing.assert_allclose(bio3d.Ks_, M)
    f0 = bio3d.W_.T @ MollifierBasis(25).values(0.0)
    np.testing.assert_allclose(st.ddy, bio3d.K * (M @ f0) / T**2, rtol=1e-12)


def test_reproduces_demo_at_its_endpoints(bio3d, demo_3d) -> None:
    tr = bio3d.rollout(demo_3d.y0, demo_3d.goal, demo_3d.duration, DT)
    np.testing.assert_allclose(bio3d.Ks_, np.eye(3), atol=1e-15)
    assert np.all(time_normalized_rmse(tr, demo_3d, demo_3d.duration) <= 0.01)


def test_rollout_is_an_exact_roto_dilatation(bio3d, demo_3d) -> None:
    """M x_d = x, so also -K (g - y0) u = M (-K x_d u): the path is y0 + M (z - y_d0)."""
    T = demo_3d.duration
    z = bio3d.rollout(demo_3d.y0, demo_3d.goal, T, DT)
    y0 = demo_3d.y0 + np.array([0.05, 0.1, -0.1])
    g = demo_3d.goal + np.array([0.1, -0.3, 0.3])
    tr = bio3d.rollout(y0, g, T, DT)
    M = bio3d.Ks_
    ratio = np.linalg.norm(g - y0) / np.linalg.norm(demo_3d.goal - demo_3d.y0)
    np.testing.assert_allclose((M / ratio) @ (M / ratio).T, np.eye(3), atol=1e-12)
    assert np.linalg.det(M / ratio) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(tr.y, y0 + (z.y - demo_3d.y0) @ M.T, atol=1e-10)


def test_no_overscaling_when_one_axis_barely_moves(demo_3d) -> None:
    demo = close_endpoint_demo(demo_3d, axis=2, gap=1e-4)
    g = demo.goal + np.array([0.0, 0.0, 0.1])
    T = demo.duration
    amplitude = np.abs(demo.y - demo.y0).max()
    tr = DMPBioPlus().fit(demo).rollout(demo.y0, g, T, DT)
    assert np.abs(tr.y - demo.y0).max() < 1.5 * amplitude
    assert np.linalg.norm(tr.y[-1] - g) < 1e-3


def test_goal_equal_to_start_gives_the_formulations_zero_scaling(bio3d, demo_3d) -> None:
    """g = y0: M = 0 and the -K(g - y0)u term vanishes, so y stays at y0."""
    traj = bio3d.rollout(demo_3d.y0, demo_3d.y0, demo_3d.duration, DT)
    assert np.abs(traj.y - demo_3d.y0).max() < 1e-12


def test_no_mirroring_in_3d() -> None:
    """Antiparallel and x-reversed targets: M is a proper rotation, the handedness is kept."""
    demo = twisted_demo()
    T = demo.duration
    m = DMPBioPlus().fit(demo)
    v_demo = signed_volume(m.rollout(demo.y0, demo.goal, T, DT), T)
    assert abs(v_demo) > 1e-4
    targets = (
        demo.y0 - (demo.goal - demo.y0),
        demo.goal * np.array([-1.0, 1.0, 1.0]) + np.array([0.0, 0.3, 0.2]),
    )
    for g in targets:
        tr = m.rollout(demo.y0, g, T, DT)
        assert np.linalg.det(m.Ks_) > 0
        assert np.sign(signed_volume(tr, T)) == np.sign(v_demo)


def test_no_mirroring_in_1d(demo_1d) -> None:
    """In 1-D M = |x|/|x_d| has no sign; Fig. 1c's target does not flip the hump.

    See docs/method.md §4.
    """
    T = demo_1d.duration
    g = -demo_1d.goal
    bio = DMPBioPlus().fit(demo_1d)
    tr = bio.rollout(demo_1d.y0, g, T, DT)
    cls = variants.create("dmp").fit(demo_1d).rollout(demo_1d.y0, g, T, DT)
    assert bio.Ks_[0, 0] == pytest.approx(
        abs(g - demo_1d.y0[0]) / abs(demo_1d.goal - demo_1d.y0)[0]
    )
    demo_peak = demo_1d.y.max() - demo_1d.y0[0]
    assert tr.y.max() - demo_1d.y0[0] > 0.3 * demo_peak  # still rises first
    assert cls.y.max() - demo_1d.y0[0] < 1e-3 * demo_peak  # the classical DMP only goes down
    assert cls.y.min() == pytest.approx(demo_1d.y0[0] - demo_peak, rel=0.01)  # mirrored


def test_unsupported_features_raise(bio3d, demo_3d) -> None:
    bio3d.start(demo_3d.y0, demo_3d.goal, demo_3d.duration)
    with pytest.raises(UnsupportedFeature):
        bio3d.set_via_points("obstacle", [[0.1, 0.2, 0.3]])
    with pytest.raises(UnsupportedFeature):
        bio3d.reverse()
