"""Unit-quaternion maps and Jacobians (paper App. A, docs/method-pose.md §2 and §4)."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants.core import quaternion as qt
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
vec3 = arrays(np.float64, 3, elements=finite)
quat = arrays(np.float64, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 1e-3)
# rotation vectors with norm below π (away from the π ambiguity)
angles = st.floats(0.0, 3.1, allow_nan=False)
tiny_angles = st.floats(0.0, 2e-4, allow_nan=False)
axes = vec3.filter(lambda v: np.linalg.norm(v) > 1e-2).map(lambda v: v / np.linalg.norm(v))


def _fd(f, x: np.ndarray, dx: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return (f(x + h * dx) - f(x - h * dx)) / (2 * h)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


# ---------------------------------------------------------------- algebra
def test_product_matches_hamilton_rules():
    i, j, k = np.eye(4)[1], np.eye(4)[2], np.eye(4)[3]
    np.testing.assert_allclose(qt.product(i, j), k)
    np.testing.assert_allclose(qt.product(j, i), -k)
    np.testing.assert_allclose(qt.product(i, i), [-1, 0, 0, 0])


@given(quat, quat)
def test_inverse_and_conjugate(q1, q2):
    np.testing.assert_allclose(qt.product(q1, qt.inverse(q1)), qt.IDENTITY, atol=1e-12)
    # conj(Q1 Q2) = conj(Q2) conj(Q1), up to rounding (the compiled product may fuse
    # multiply-adds, so a component that cancels to 0 on one side can be ±1e-17 on the other)
    np.testing.assert_allclose(
        qt.conjugate(qt.product(q1, q2)),
        qt.product(qt.conjugate(q2), qt.conjugate(q1)),
        rtol=1e-7,
        atol=1e-15,
    )


def test_inverse_of_zero_is_zero_and_normalize_rejects_it():
    np.testing.assert_array_equal(qt.inverse(np.zeros(4)), np.zeros(4))
    with pytest.raises(ValueError, match="zero norm"):
        qt.normalize([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        qt.log([1.0, 0.0, 0.0])


# ---------------------------------------------------------------- log / exp
@given(quat)
def test_exp_log_is_identity_up_to_sign(q):
    q = q / np.linalg.norm(q)
    back = qt.exp(qt.log(q))
    assert min(np.abs(back - q).max(), np.abs(back + q).max()) < 1e-12


@given(axes, angles)
def test_log_exp_is_identity_below_pi(axis, angle):
    eta = angle * axis
    np.testing.assert_allclose(qt.log(qt.exp(eta)), eta, atol=1e-12)


def test_log_exp_at_identity_and_vectorized():
    np.testing.assert_array_equal(qt.log(qt.IDENTITY), np.zeros(3))
    np.testing.assert_array_equal(qt.exp(np.zeros(3)), qt.IDENTITY)
    etas = np.random.default_rng(0).normal(size=(5, 7, 3))
    assert qt.exp(etas).shape == (5, 7, 4)
    np.testing.assert_allclose(np.linalg.norm(qt.exp(etas), axis=-1), 1.0)


@given(quat, quat)
@example(np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0, 0.0]))  # exactly 180 degrees
def test_diff_selects_shortest_rotation_and_is_antipodal_invariant(q1, q2):
    q1, q2 = q1 / np.linalg.norm(q1), q2 / np.linalg.norm(q2)
    d = qt.diff(q1, q2)
    assert d[0] >= 0.0
    assert np.linalg.norm(qt.logdiff(q1, q2)) <= np.pi + 1e-12
    # Q and -Q are the same orientation: the log difference does not change -- except
    # exactly at 180 degrees, where +pi k and -pi k are the same rotation (docs/method-pose.md §5.3)
    a, b = qt.logdiff(q1, -q2), qt.logdiff(q1, q2)
    if abs(float(np.dot(q1, q2))) > 1e-9:
        np.testing.assert_allclose(a, b, atol=1e-12)
    else:
        ea, eb = qt.exp(a), qt.exp(b)
        assert min(np.abs(ea - eb).max(), np.abs(ea + eb).max()) < 1e-12
    np.testing.assert_allclose(qt.angle(-q1, q2), qt.angle(q1, q2), atol=1e-12)


def test_logdiff_near_pi_is_well_defined():
    axis = np.array([0.0, 0.0, 1.0])
    q = _rotation(axis, np.pi - 1e-9)
    eta = qt.logdiff(q, qt.IDENTITY)
    np.testing.assert_allclose(eta, (np.pi - 1e-9) * axis, atol=1e-12)
    # just past π the shortest rotation goes the other way round
    eta = qt.logdiff(_rotation(axis, np.pi + 1e-3), qt.IDENTITY)
    np.testing.assert_allclose(eta, -(np.pi - 1e-3) * axis, atol=1e-12)


def test_unwrap_and_log_sequence_are_continuous_beyond_pi():
    axis = np.array([0.0, 1.0, 0.0])
    ang = np.linspace(0.0, 1.5 * np.pi, 200)
    q = np.array([_rotation(axis, a) for a in ang])
    q[1::3] *= -1.0  # random-looking sign flips, as a tracker could produce
    u = qt.unwrap(q)
    assert np.all(np.sum(u[1:] * u[:-1], axis=1) > 0)
    y = qt.log_sequence(q, q[0])
    np.testing.assert_allclose(y, ang[:, None] * axis, atol=1e-12)
    # the per-sample hemisphere selection jumps at π (the pitfall of docs/method-pose.md §5.2)
    jumpy = qt.logdiff(q, q[0])
    assert np.max(np.linalg.norm(np.diff(jumpy, axis=0), axis=1)) > 3.0


# ---------------------------------------------------------------- Jacobians
@settings(max_examples=60)
@given(axes, st.one_of(angles, tiny_angles), vec3)
def test_jacobian_maps_log_rate_to_angular_velocity(axis, angle, eta_dot):
    """ω from finite-differenced Q(t) = exp(η(t)) equals J_η η̇ (eq. 21)."""
    eta = angle * axis
    dq = _fd(qt.exp, eta, eta_dot)
    omega = qt.angular_velocity(qt.exp(eta), dq)
    np.testing.assert_allclose(qt.jacobian(eta) @ eta_dot, omega, atol=1e-8)


@given(axes, st.one_of(angles, tiny_angles, st.floats(3.1, 3.14159)))
def test_jacobian_inverse_is_exact(axis, angle):
    eta = angle * axis
    np.testing.assert_allclose(qt.jacobian_inv(eta) @ qt.jacobian(eta), np.eye(3), atol=1e-12)


@settings(max_examples=60)
@given(axes, st.one_of(angles, tiny_angles), vec3)
def test_jacobian_derivatives_match_finite_differences(axis, angle, eta_dot):
    eta = angle * axis
    np.testing.assert_allclose(
        qt.jacobian_dot(eta, eta_dot), _fd(qt.jacobian, eta, eta_dot), atol=1e-8
    )
    np.testing.assert_allclose(
        qt.jacobian_inv_dot(eta, eta_dot), _fd(qt.jacobian_inv, eta, eta_dot), atol=1e-8
    )


def test_jacobians_at_identity():
    z = np.zeros(3)
    v = np.array([0.3, -0.2, 0.5])
    np.testing.assert_array_equal(qt.jacobian(z), np.eye(3))
    np.testing.assert_array_equal(qt.jacobian_inv(z), np.eye(3))
    np.testing.assert_allclose(qt.jacobian_dot(z, v) @ v, 0.0, atol=1e-15)
    np.testing.assert_allclose(qt.jacobian_inv_dot(z, v) @ v, 0.0, atol=1e-15)


def test_taylor_and_closed_forms_agree_at_the_switch():
    th = np.array([qt.SMALL_ANGLE * (1 - 1e-12), qt.SMALL_ANGLE * (1 + 1e-12)])
    for c in qt._coefficients(th):
        assert abs(c[1] - c[0]) <= 1e-11 * abs(c[1])


def test_jacobian_matches_paper_k_form():
    """The k-free forms equal eqs. (23) and (24) written with k and θ_2 = θ/2."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        t2 = rng.uniform(0.05, 1.5)
        kk = np.outer(k, k)
        K = qt.skew(k)
        J23 = kk + np.sin(t2) * np.cos(t2) / t2 * (np.eye(3) - kk) + np.sin(t2) ** 2 / t2 * K
        J24 = kk + t2 * np.cos(t2) / np.sin(t2) * (np.eye(3) - kk) - t2 * K
        np.testing.assert_allclose(qt.jacobian(2 * t2 * k), J23, atol=1e-12)
        np.testing.assert_allclose(qt.jacobian_inv(2 * t2 * k), J24, atol=1e-12)


# ---------------------------------------------------------------- state maps
@settings(max_examples=40)
@given(axes, angles, vec3, vec3, quat)
def test_state_maps_round_trip(axis, angle, deta, ddeta, q0):
    q0 = q0 / np.linalg.norm(q0)
    eta = angle * axis
    q, w, dw = qt.log_to_quat_state(eta, deta, ddeta, q0)
    e2, de2, dde2 = qt.quat_to_log_state(q, w, dw, q0)
    np.testing.assert_allclose(e2, eta, atol=1e-10)
    np.testing.assert_allclose(de2, deta, atol=1e-9)
    np.testing.assert_allclose(dde2, ddeta, atol=1e-8)


def test_angular_acceleration_matches_finite_differences_of_a_trajectory():
    """ω̇ = J η̈ + J̇ η̇ (eq. 25) against finite differences of ω(t) along η(t)."""
    q0 = qt.normalize([0.3, 0.1, -0.5, 0.8])

    def eta(t):
        return np.array([0.7 * np.sin(t), 0.4 * t * t, -0.2 + 0.5 * np.cos(2 * t)])

    def omega(t, h=1e-6):
        dq = (qt.product(qt.exp(eta(t + h)), q0) - qt.product(qt.exp(eta(t - h)), q0)) / (2 * h)
        return qt.angular_velocity(qt.product(qt.exp(eta(t)), q0), dq)

    t, h = 0.8, 1e-4
    de = (eta(t + h) - eta(t - h)) / (2 * h)
    dde = (eta(t + h) - 2 * eta(t) + eta(t - h)) / h**2
    _, w, dw = qt.log_to_quat_state(eta(t), de, dde, q0)
    np.testing.assert_allclose(w, omega(t), atol=1e-6)
    np.testing.assert_allclose(dw, (omega(t + h) - omega(t - h)) / (2 * h), atol=1e-5)


def test_quaternion_derivatives_invert_angular_rates():
    q = qt.normalize([0.2, -0.4, 0.1, 0.9])
    w, dw = np.array([0.3, -1.2, 0.7]), np.array([2.0, 0.5, -0.4])
    dq, ddq = qt.quat_derivatives(q, w, dw)
    assert abs(q @ dq) < 1e-14  # tangent to S³
    np.testing.assert_allclose(qt.angular_velocity(q, dq), w, atol=1e-14)
    np.testing.assert_allclose(qt.angular_acceleration(q, ddq), dw, atol=1e-14)


# ---------------------------------------------------------------- the interpreted reference
#: Applies every map of the row loop, and the pose decoding, to fixed random rows (JSON).
_EVERY_MAP = """
import json
import dmpbench
import numpy as np
from dmpbench.variants.compiled import quaternion_rows as qr
rng = np.random.default_rng(1)
out = {}
for name, spec in qr.MAPS.items():
    args = [rng.uniform(-1.5, 1.5, size=(6, w)) for w in spec.inputs]
    if name == "coefficients":  # angles on both sides of the series' switch
        args = [np.abs(args[0]) * 2]
    out[name] = [o.tolist() for o in qr.apply(name, *args)]
buf = np.empty(27)
qr.decode_pose(*(rng.normal(size=3) for _ in range(6)), np.array([0.5, 0.5, 0.5, 0.5]), buf)
out["decode_pose"] = [buf.tolist()]
print(json.dumps(out))
"""


def test_every_map_gives_the_same_bits_interpreted_and_compiled() -> None:
    """With ``NUMBA_DISABLE_JIT=1`` the maps run as Python: the same numbers, bit for bit,
    so the compiled code can be debugged and covered as Python."""
    import json
    import os
    import subprocess
    import sys

    def run(**env: str) -> dict[str, list[list[float]]]:
        done = subprocess.run(
            [sys.executable, "-c", _EVERY_MAP],
            env={**os.environ, **env},
            capture_output=True,
            text=True,
            check=True,
        )
        result: dict[str, list[list[float]]] = json.loads(done.stdout)
        return result

    compiled, interpreted = run(), run(NUMBA_DISABLE_JIT="1")
    assert len(compiled) == 19  # the 18 maps of the row loop and decode_pose
    for name, outputs in compiled.items():
        for got, want in zip(interpreted[name], outputs, strict=True):
            np.testing.assert_array_equal(np.array(got), np.array(want), err_msg=name)
