"""The DMP++ cycle's compiled pieces against the general equations they shortcut.

The state update (:func:`~dmpbench.variants.compiled.dmp_pp_cycle.state_update`) must give
the bits of the general RLS update for a symmetric ``P``, and the late-goal prediction's
bounds (:func:`~dmpbench.variants.compiled.late_goal.paper_update_effect`) must never change
a verdict of the rule they bound (docs/method.md §5.9, §5.13).
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants import Changes
from dmpbench.variants.compiled.dmp_pp_cycle import CFG, CFG_SIZE, KERN, state_update
from dmpbench.variants.compiled.late_goal import (
    ACCELERATION_MARGIN,
    FOLLOWS,
    JUMP,
    MISS,
    PEAK,
    paper_update_effect,
)
from dmpbench.variants.compiled.phase import PHASE
from dmpbench.variants.core.rls import rls_update_satisfied
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants


def _symmetric_prior(rng: np.random.Generator, N: int) -> np.ndarray:
    A = rng.normal(size=(N, N))
    P = A @ A.T / N + 0.1 * np.eye(N)
    return 0.5 * (P + P.T)  # exactly symmetric, as P_0 is made


def _state_arrays(rng: np.random.Generator, N: int, r: np.ndarray):
    kern = KERN.zeros(N)
    for row in (KERN.phi, KERN.dphi, KERN.ddphi_prev):
        kern[row] = rng.normal(size=N)
    phase = PHASE.zeros()
    phase[PHASE.sdot] = rng.uniform(0.05, 2.0)
    cfg = np.zeros(CFG_SIZE)
    cfg[[CFG.eps_p, CFG.eps_v, CFG.eps_a]] = r
    cfg[CFG.sdot_prev] = rng.uniform(0.05, 2.0)
    H = np.column_stack(
        [
            kern[KERN.phi],
            kern[KERN.dphi] * phase[PHASE.sdot],
            kern[KERN.ddphi_prev] * (cfg[CFG.sdot_prev] * cfg[CFG.sdot_prev]),  # x * x, not pow
        ]
    )
    return kern, cfg, phase, H


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 40), st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_state_update_gives_the_bits_of_the_general_update(N: int, seed: int, cycles: int) -> None:
    """Eq. (14b) with the state constraints: equal bit for bit, cycle after cycle."""
    rng = np.random.default_rng(seed)
    P = _symmetric_prior(rng, N)
    want = P.copy()
    for _ in range(cycles):
        r = rng.uniform(1e-6, 1.0, 3)
        kern, cfg, phase, H = _state_arrays(rng, N, r)
        assert state_update(P, kern, cfg, phase) == 0
        rls_update_satisfied(want, H, r)
        np.testing.assert_array_equal(P, want)
        np.testing.assert_array_equal(kern[KERN.ht : KERN.ht + 3], H.T)  # the rows it used
    assert np.array_equal(P, P.T)


def test_a_singular_state_update_reports_it_and_leaves_p() -> None:
    rng = np.random.default_rng(1)
    kern, cfg, phase, _ = _state_arrays(rng, 6, np.zeros(3))
    P = np.zeros((6, 6))
    assert state_update(P, kern, cfg, phase) != 0
    assert not P.any()


def _exact_verdict(W, P, phi1, dz, und, cur, c, rows, KsT, limits) -> int:
    """The rule of docs/method.md §5.13 evaluated in full, without any bound."""
    eps_f, tol, a_ref = limits
    Ph = P @ phi1
    left = und + (1.0 - phi1 @ Ph / eps_f) * dz
    margin = (ACCELERATION_MARGIN - 1.0) * a_ref
    if np.linalg.norm(left @ KsT) > tol:
        return MISS
    step = np.linalg.norm(dz @ KsT) / eps_f
    if abs(c @ (cur @ Ph)) * step > margin:
        return JUMP
    before = rows @ W
    after = before + np.outer(rows @ Ph, dz / eps_f)
    peak_before = np.linalg.norm(before @ KsT, axis=1).max()
    if np.linalg.norm(after @ KsT, axis=1).max() > max(peak_before, a_ref) + margin:
        return PEAK
    return FOLLOWS


def _late_goal_case(seed: int, log_move: float, log_keep: float, log_c: float, identity: bool):
    rng = np.random.default_rng(seed)
    N, n, M = 12, 3, 20
    P = _symmetric_prior(rng, N)
    W = rng.normal(size=(N, n))
    phi1 = np.abs(rng.normal(size=N))
    dz = rng.normal(size=n) * 10.0**log_move
    und = rng.normal(size=n) * 1e-4
    cur = rng.normal(size=(3, N))
    c = rng.normal(size=3) * 10.0**log_c
    rows = rng.normal(size=(M, N))
    KsT = np.eye(n) if identity else rng.normal(size=(n, n))
    a_ref = float(np.linalg.norm(rows @ W @ KsT, axis=1).max())
    eps_f = float(phi1 @ P @ phi1) / (1.0 - 10.0**log_keep)  # keeps 10^log_keep of the move
    limits = np.array([eps_f, 1e-3, a_ref])
    return W, P, phi1, dz, und, cur, c, rows, KsT, limits


@settings(max_examples=80, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(-3.0, 2.0),
    st.floats(-8.0, -0.1),
    st.floats(-3.0, 0.5),
    st.booleans(),
)
def test_the_late_goal_bounds_never_change_a_verdict(
    seed: int, log_move: float, log_keep: float, log_c: float, identity: bool
) -> None:
    """MISS, JUMP, PEAK or FOLLOWS as the rule evaluated in full says, whatever was bounded."""
    case = _late_goal_case(seed, log_move, log_keep, log_c, identity)
    W, P, phi1, dz, und, cur, c, rows, KsT, limits = case
    norms = np.sqrt((rows * rows).sum(axis=1))
    Ph, left = np.empty(phi1.shape[0]), np.empty(dz.shape[0])
    got = paper_update_effect(
        W,
        P,
        phi1,
        dz,
        und,
        cur,
        (c[0], c[1], c[2]),
        rows,
        float(norms.max()),
        np.ascontiguousarray(KsT),
        identity,
        limits,
        Ph,
        left,
    )
    assert got == _exact_verdict(*case)
    np.testing.assert_allclose(Ph, P @ phi1, rtol=1e-12, atol=1e-14)


def test_the_cycle_refuses_a_goal_of_another_length() -> None:
    """The compiled cycle checks the length of the goal it copies (it takes no Python checks)."""
    demo = demos.load("comp_scalings")
    v = variants.create("dmp_pp", n_kernels=12).fit(demo)
    v.start(demo.y0, demo.goal, 5.0)
    with pytest.raises(ValueError, match="another length"):
        v._step(0.002, Changes(goal=np.zeros(4)))
