"""Spatial scalings: rot-min rotation (DMP-rot) and roto-dilatation (DMP-bio+).

See docs/method.md §3 and §4.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants.core.scaling import (
    SCALINGS,
    DiagonalScaling,
    RotationScaling,
    RotoDilatation,
    givens_alignment,
    make_scaling,
    minimum_rotation,
)
from hypothesis import given, settings
from hypothesis import strategies as st

ROT = RotationScaling()
RD = RotoDilatation()

#: Fig. 2 demo endpoints (docs/method-scenarios.md §2) and the four targets g = g_d + Δ.
YD0 = np.array([0.0, 0.0, -0.79986])
GD = np.array([0.6, 0.6, -0.39986])
DELTAS = {
    "a": (-0.5, 0.6, 0.0),
    "b": (-0.4, -0.2, 0.0),
    "c": (-1.2, 0.6, -0.3),
    "d": (0.1, -0.3, 0.3),
}


def assert_proper_rotation(R: np.ndarray, atol: float = 1e-12) -> None:
    n = R.shape[0]
    np.testing.assert_allclose(R @ R.T, np.eye(n), atol=atol)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=atol)


# --------------------------------------------------------------------------- registry
def test_scalings_are_registered_by_name() -> None:
    assert SCALINGS["rot"] is RotationScaling
    assert SCALINGS["rotodilation"] is RotoDilatation
    assert isinstance(make_scaling("rot"), RotationScaling)
    assert isinstance(make_scaling("rotodilation"), RotoDilatation)


# --------------------------------------------------------------------------- rot-min
def test_rot_min_is_rodrigues_about_the_cross_product_axis() -> None:
    xd = GD - YD0
    x = GD + np.array(DELTAS["a"]) - YD0
    Ks = ROT.matrix(xd, x)
    ratio = np.linalg.norm(x) / np.linalg.norm(xd)
    R = Ks / ratio
    nd, n = xd / np.linalg.norm(xd), x / np.linalg.norm(x)
    k = np.cross(nd, n)
    k /= np.linalg.norm(k)
    theta = np.arccos(nd @ n)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R_ref = np.eye(3) + np.sin(theta) * kx + (1 - np.cos(theta)) * kx @ kx
    np.testing.assert_allclose(R, R_ref, atol=1e-14)
    np.testing.assert_allclose(R @ k, k, atol=1e-14)  # the axis is fixed
    np.testing.assert_allclose(Ks @ xd, x, atol=1e-14)


@pytest.mark.parametrize("case", sorted(DELTAS))
def test_fig2_scale_factors(case: str) -> None:
    """rot/bio+ scale ||g - y0||/||g_d - y_d0|| of the docs/method-scenarios.md §2 table."""
    expected = {"a": 1.353, "b": 0.640, "c": 1.434, "d": 1.103}[case]
    xd = GD - YD0
    x = GD + np.array(DELTAS[case]) - YD0
    for scaling in (ROT, RD):
        Ks = scaling.matrix(xd, x)
        ratio = np.cbrt(np.linalg.det(Ks))  # det(ratio·R) = ratio^3 for a proper rotation
        assert ratio == pytest.approx(expected, abs=5e-4)
        np.testing.assert_allclose(Ks @ xd, x, atol=1e-14)
        assert_proper_rotation(Ks / ratio)


@pytest.mark.parametrize("case", sorted(DELTAS))
def test_rotodilation_maps_endpoints_but_is_not_rot_min(case: str) -> None:
    """docs/method.md §4: in 3-D Ginesi's M maps x_d to x but differs from the minimum rotation."""
    xd = GD - YD0
    x = GD + np.array(DELTAS[case]) - YD0
    M, Ks = RD.matrix(xd, x), ROT.matrix(xd, x)
    np.testing.assert_allclose(M @ xd, x, atol=1e-14)
    assert np.abs(M - Ks).max() > 1e-3
    # rot-min has the smallest rotation angle among rotations taking n_d to n
    ratio = np.linalg.norm(x) / np.linalg.norm(xd)
    angle = [np.arccos(np.clip((np.trace(A / ratio) - 1) / 2, -1, 1)) for A in (Ks, M)]
    assert angle[0] < angle[1]


def test_antiparallel_3d_is_a_180_degree_rotation() -> None:
    """[M] returns R = I for n = -n_d; ours is a proper half-turn mapping n_d to n."""
    xd = np.array([0.6, 0.6, 0.4])
    x = -2.0 * xd
    Ks = ROT.matrix(xd, x)
    R = Ks / 2.0
    assert_proper_rotation(R)
    np.testing.assert_allclose(R @ xd, -xd, atol=1e-14)
    np.testing.assert_allclose(Ks @ xd, x, atol=1e-14)
    # a half-turn: trace = -1, its axis is orthogonal to n_d
    assert np.trace(R) == pytest.approx(-1.0, abs=1e-12)
    w, v = np.linalg.eig(R)
    axis = np.real(v[:, np.argmin(np.abs(w - 1.0))])
    assert abs(axis @ xd) < 1e-12
    # unlike the classical scaling, which is a point reflection (det = -1)
    assert np.linalg.det(DiagonalScaling().matrix(xd, x)) < 0


def test_parallel_is_identity_times_ratio() -> None:
    xd = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(ROT.matrix(xd, 3.0 * xd), 3.0 * np.eye(3), atol=1e-14)
    np.testing.assert_allclose(ROT.matrix(xd, xd), np.eye(3), atol=1e-15)


def test_one_dof_reduces_to_classical_scaling() -> None:
    """For n = 1, K_s = sign · ratio (mirroring included); bio+'s M has no sign.

    See docs/method.md §3.
    """
    for xd, x in ((0.3, -0.6), (-0.2, -0.1), (0.5, 0.25)):
        a, b = np.array([xd]), np.array([x])
        np.testing.assert_allclose(ROT.matrix(a, b), [[x / xd]], rtol=1e-15)
        np.testing.assert_allclose(RD.matrix(a, b), [[abs(x) / abs(xd)]], rtol=1e-15)


@pytest.mark.parametrize("scaling", [ROT, RD])
def test_zero_length_demo_vector_raises(scaling) -> None:
    with pytest.raises(ValueError, match="zero length"):
        scaling.matrix(np.zeros(3), np.array([0.3, -0.1, 0.2]))


@pytest.mark.parametrize("scaling", [ROT, RD])
def test_goal_at_start_gives_zero_scaling(scaling) -> None:
    """x = 0: the scale factor ||x||/||x_d|| is 0, so K_s = 0 whatever the rotation."""
    np.testing.assert_array_equal(scaling.matrix(np.array([0.3, -0.1, 0.2]), np.zeros(3)), 0.0)


# --------------------------------------------------------------------------- properties
unit_scale = st.floats(0.1, 10.0)


@st.composite
def vector_pairs(draw):
    """(x_d, x) in R^n, n = 2..6, including near-parallel and near-antiparallel pairs."""
    n = draw(st.integers(2, 6))
    comp = st.floats(-1.0, 1.0, allow_nan=False)
    xd = np.array(draw(st.lists(comp, min_size=n, max_size=n)))
    if np.linalg.norm(xd) < 1e-3:
        xd[0] = 1.0
    kind = draw(st.sampled_from(["random", "parallel", "antiparallel"]))
    if kind == "random":
        x = np.array(draw(st.lists(comp, min_size=n, max_size=n)))
        if np.linalg.norm(x) < 1e-3:
            x[-1] = -1.0
    else:
        eps = 10.0 ** -draw(st.integers(0, 17))
        pert = np.array(draw(st.lists(comp, min_size=n, max_size=n)))
        sign = 1.0 if kind == "parallel" else -1.0
        x = draw(unit_scale) * (sign * xd / np.linalg.norm(xd) + eps * pert)
        if np.linalg.norm(x) < 1e-3:
            x = sign * xd
    return xd, x


@settings(max_examples=300, deadline=None)
@given(vector_pairs())
def test_rotation_is_proper_and_maps_xd_to_x(pair) -> None:
    xd, x = pair
    Ks = ROT.matrix(xd, x)
    ratio = np.linalg.norm(x) / np.linalg.norm(xd)
    R = Ks / ratio
    assert_proper_rotation(R, atol=1e-12)
    np.testing.assert_allclose(Ks @ xd, x, atol=1e-12 * max(1.0, np.linalg.norm(x)))
    # minimal: R acts only in span{x_d, x}, so vectors orthogonal to both stay fixed
    # (checked where the plane is well defined; an antiparallel pair only fixes the axis)
    _, sv, vt = np.linalg.svd(np.column_stack([xd / np.linalg.norm(xd), x / np.linalg.norm(x)]).T)
    if sv[1] > 1e-6:
        for w in vt[2:]:
            np.testing.assert_allclose(R @ w, w, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(vector_pairs())
def test_rotodilation_is_proper_and_maps_xd_to_x(pair) -> None:
    xd, x = pair
    M = RD.matrix(xd, x)
    ratio = np.linalg.norm(x) / np.linalg.norm(xd)
    assert_proper_rotation(M / ratio, atol=1e-12)
    np.testing.assert_allclose(M @ xd, x, atol=1e-12 * max(1.0, np.linalg.norm(x)))


@settings(max_examples=200, deadline=None)
@given(
    st.integers(1, 9).flatmap(
        lambda n: st.lists(st.floats(-5, 5, allow_nan=False), min_size=n, max_size=n)
    )
)
def test_givens_alignment_rotates_onto_e1(values) -> None:
    x = np.array(values)
    if np.linalg.norm(x) < 1e-6:
        x[0] = 1.0
    A = givens_alignment(x)
    n = x.shape[0]
    np.testing.assert_allclose(A @ A.T, np.eye(n), atol=1e-12)
    if n == 1:
        assert A[0, 0] == 1.0  # docs/method.md §4: A = 1, no sign
        return
    assert np.linalg.det(A) == pytest.approx(1.0, abs=1e-12)
    e1 = np.zeros(n)
    e1[0] = np.linalg.norm(x)
    np.testing.assert_allclose(A @ x, e1, atol=1e-12 * np.linalg.norm(x))


def test_minimum_rotation_needs_nothing_beyond_unit_inputs() -> None:
    u = np.array([1.0, 0.0])
    np.testing.assert_allclose(
        minimum_rotation(u, np.array([0.0, 1.0])), [[0, -1], [1, 0]], atol=1e-15
    )
