"""Pose states report the spatial angular velocity and acceleration (docs/method-pose.md §3)."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.scenarios import scenario as sc
from dmpbench.scenarios.pose import packing_demo
from dmpbench.variants.core import quaternion as qt
from dmpbench.variants.pose.data import PoseState
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dmpbench import variants

rates = arrays(np.float64, 3, elements=st.floats(-2.0, 2.0, allow_nan=False))
unit = arrays(np.float64, 4, elements=st.floats(-1.0, 1.0, allow_nan=False)).filter(
    lambda q: np.linalg.norm(q) > 0.1
)


@settings(max_examples=50, deadline=None)
@given(rate=rates, q0=unit, t=st.floats(0.0, 1.5))
def test_a_constant_rate_rotation_reports_its_rate(
    rate: np.ndarray, q0: np.ndarray, t: float
) -> None:
    """``Q(t) = exp(t ω₀) * Q₀``: the decoded ``dy`` is ``[ṗ, ω₀]`` and ``ddy`` ``[p̈, 0]``."""
    p, dp, ddp = np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0])
    out = np.empty(27)
    q0 = qt.normalize(q0)
    qt.decode_pose(p, dp, ddp, t * rate, rate, np.zeros(3), q0, out)
    y, dy, ddy = out[:7], out[7:13], out[13:19]
    np.testing.assert_array_equal(y[:3], p)
    np.testing.assert_allclose(y[3:], qt.product(qt.exp(t * rate), q0), atol=1e-15)
    np.testing.assert_array_equal(dy[:3], dp)
    np.testing.assert_array_equal(ddy[:3], ddp)
    np.testing.assert_allclose(dy[3:], rate, atol=1e-13)
    np.testing.assert_allclose(ddy[3:], 0.0, atol=1e-13)


def test_pose_states_hold_the_quaternion_derivatives_under_their_own_names() -> None:
    demo = packing_demo()
    v = variants.create("dmp_pose").fit(demo)
    v.start(demo.y0, demo.goal, 2.0)
    for _ in range(100):
        state = v.step(0.004)
    assert isinstance(state, PoseState)
    assert state.y.shape == (7,) and state.dy.shape == (6,) and state.ddy.shape == (6,)
    dq, ddq = qt.quat_derivatives(state.quaternion, state.omega, state.domega)
    np.testing.assert_allclose(state.dq, dq, atol=1e-15)
    np.testing.assert_allclose(state.ddq, ddq, atol=1e-14)
    np.testing.assert_array_equal(state.omega, state.dy[3:])
    assert v.n_rates == 6 and v.orientation_variant.n_rates == 3


@pytest.mark.parametrize("variant", ["dmp_pose", "dmp_pp_pose", "mp_cartesian_dmp"])
def test_the_reported_angular_velocity_is_movement_primitives_convention(variant: str) -> None:
    """On one pose cell the reported ``ω`` is pytransform3d's ``quaternion_gradient`` of the
    executed quaternions (the global-frame rates movement_primitives' ``CartesianDMP``
    integrates), to the central differences' ``O(dt²)``."""
    pr = pytest.importorskip("pytransform3d.rotations")
    if variant.startswith("mp_"):
        pytest.importorskip("movement_primitives")
    cell = run_cell(sc.get("pose_box_displaced"), variant)
    assert cell.status == "ok", cell.note
    tr = cell.trajectory
    assert tr is not None and tr.dy.shape == (len(tr.t), 6)
    dt = np.diff(tr.t)
    keep = slice(1, -1)
    assert np.allclose(dt, dt[0], rtol=1e-9), "the check needs equal steps"
    omega_fd = pr.quaternion_gradient(tr.y[:, 3:], dt=float(dt[0]))
    omega = tr.dy[:, 3:]
    scale = float(np.abs(omega).max())
    assert scale > 0.05  # the cell turns
    assert np.abs(omega_fd[keep] - omega[keep]).max() < 2e-3 * scale
