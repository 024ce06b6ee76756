"""Every variant's default gains, kernels and tolerances are the documented ones.

Each value is asserted against the number written in docs/method.md (section in the comment),
so that a change of a default is a failing test that names the documentation to update, not a
drift found only by comparing the committed reports.  DMP++'s phase after ``s = 1`` is checked
against the closed-form solution of eq. (5)'s tail with the documented gains: ``d2`` and ``k2``
act only there, where no paper metric looks closely.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.variants.checks.suite import synthetic_demo
from dmpbench.variants.core.gating import LinearGating
from dmpbench.variants.core.kernels import GaussianBasis, MollifierBasis
from dmpbench.variants.dmp_pp.tolerances import PAPER_TOLERANCES, SIMULATION_TOLERANCES

from dmpbench import variants

#: docs/method.md §2-§4: K = 400, D = 2 sqrt(K + 10); §5.1: K = 300, D = 2 sqrt(310).
CLASSICAL_K, CLASSICAL_D = 400.0, 2.0 * math.sqrt(410.0)
DMP_PP_K, DMP_PP_D = 300.0, 2.0 * math.sqrt(310.0)
#: docs/method.md §5.2: d1 = 30, d2 = 100, k2 = 2000 (DMP++ and VMP's canonical system, §6).
D1, D2, K2 = 30.0, 100.0, 2000.0


@pytest.mark.parametrize("name", ["dmp", "dmp_rot", "dmp_bio_plus"])
def test_classical_family_gains_phase_and_gating(name: str) -> None:
    v = variants.create(name)
    assert v.K == CLASSICAL_K  # §2 (DMP-rot §3 and DMP-bio+ §4 share it)
    assert v.D == pytest.approx(CLASSICAL_D, rel=1e-15)
    assert v.D == pytest.approx(40.50, abs=5e-3)  # the rounded value printed in §2
    assert v.n_kernels == 25
    assert isinstance(v.gate, LinearGating) and v.gate.u_end == 0.005  # u = 1 - 0.995 s
    np.testing.assert_allclose(v.gate(np.array([0.0, 0.5, 1.0])), [1.0, 0.5025, 0.005])


@pytest.mark.parametrize("name", ["dmp", "dmp_rot"])
def test_classical_kernels_are_gmp_lib_gaussians(name: str) -> None:
    v = variants.create(name)
    assert isinstance(v.basis, GaussianBasis)
    assert v.basis.width == 1.0  # a_h = 1 (§1, §2), narrower than the GMP's 1.5
    assert v.basis.normalizer_eps == 1e-16
    assert v.basis.h == pytest.approx(1.0 / (1.0 / 24.0) ** 2)  # h = 1 / (a_h dc)^2, dc = 1/24
    np.testing.assert_allclose(v.basis.centers, np.linspace(0.0, 1.0, 25))


def test_dmp_bio_plus_uses_25_mollifier_kernels() -> None:
    v = variants.create("dmp_bio_plus")
    assert v.kernels == "mollifier" and isinstance(v.basis, MollifierBasis)  # §4
    assert v.basis.n_kernels == 25


def test_scalings_per_variant() -> None:
    assert variants.create("dmp").scaling == "classical"  # §2: diag((g - y0)./(g_d - y_d0))
    assert variants.create("dmp_rot").scaling == "rot"  # §3
    assert variants.create("dmp_bio_plus").scaling == "rotodilation"  # §4
    assert variants.create("dmp_pp").scaling == "none"  # §5.1: K_s = I


def test_dmp_pp_gains_kernels_prior_and_execution() -> None:
    v = variants.create("dmp_pp")
    assert v.K == DMP_PP_K  # §5.1
    assert v.D == pytest.approx(DMP_PP_D, rel=1e-15)
    assert v.D == pytest.approx(35.21, abs=5e-3)
    assert (v.d1, v.d2, v.k2) == (D1, D2, K2)  # §5.2
    assert v.n_kernels == 25 and v.kernel_width == 1.5  # §5.3
    assert v.metric == "acceleration" and v.prior_grid == 101 and v.prior_reg == 0.1  # §5.6
    assert v.n_search == 60 and v.execution == "online"  # §5.10, §5.11
    v.fit(synthetic_demo(2))
    assert v.basis_.h == pytest.approx(256.0)  # §1: h = 256 for N = 25, a_h = 1.5


def test_dmp_pp_tolerances_are_the_documented_simulation_set() -> None:
    """docs/method.md §5.7's table: (position, velocity, acceleration) per constraint type."""
    sim = variants.create("dmp_pp").tol
    assert sim == SIMULATION_TOLERANCES
    assert sim.initial == (1e-10, 1e-7, 1e-7)
    assert sim.final == (1e-10, 1e-7, 1e-7)
    assert sim.state == (1e-7, 1e-7, 1e-6)
    assert sim.via == 1e-8
    paper = PAPER_TOLERANCES
    assert paper.initial == paper.final == (1e-9, 1e-7, 1e-7)
    assert paper.state == (1e-6, 1e-6, 1e-4) and paper.via == 1e-7
    # adapting to a measured state defaults to the paper's set (§5.7, §5.12)
    assert variants.create("dmp_pp", adapt_to_state=True).tol == PAPER_TOLERANCES


def test_vmp_kernels_and_phase_gains() -> None:
    v = variants.create("vmp")
    assert v.n_kernels == 25 and v.kernel_width == 1.5  # §6: the GMP of §1
    assert (v.d1, v.d2, v.k2) == (D1, D2, K2)  # eq. (5), d1 = 30
    assert v.min_gap == 5e-3 and v.n_search == 60 and v.continuity is True  # §6


def _tail(tau: np.ndarray, v0: float) -> tuple[np.ndarray, np.ndarray]:
    """s - 1 and ds/dt of x'' + d2 x' + k2 x = 0, x(0) = 0, x'(0) = v0 (eq. (5), s >= 1)."""
    disc = math.sqrt(D2 * D2 - 4.0 * K2)
    r1, r2 = (-D2 + disc) / 2.0, (-D2 - disc) / 2.0
    e1, e2 = np.exp(r1 * tau), np.exp(r2 * tau)
    return v0 * (e1 - e2) / (r1 - r2), v0 * (r1 * e1 - r2 * e2) / (r1 - r2)


def test_documented_tail_poles_and_overshoot() -> None:
    """The numbers docs/method.md §5.2 quotes follow from the gains."""
    disc = math.sqrt(D2 * D2 - 4.0 * K2)
    assert (-D2 + disc) / 2.0 == pytest.approx(-27.6, abs=0.05)
    assert (-D2 - disc) / 2.0 == pytest.approx(-72.4, abs=0.05)
    tau = np.linspace(0.0, 0.3, 30001)
    for duration, s_max in ((6.0, 1.0013), (3.0, 1.0025)):
        x, _ = _tail(tau, 1.0 / duration)
        assert 1.0 + x.max() == pytest.approx(s_max, abs=1e-4)


@pytest.mark.parametrize(("duration", "dt"), [(1.0, 0.01), (2.3, 0.004)])
def test_dmp_pp_phase_after_one_is_the_closed_form_tail(duration: float, dt: float) -> None:
    """s = t / T_f up to s = 1, then the exact solution of the tail with d2 = 100, k2 = 2000.

    A 5 % change of d2 or k2 moves s - 1 by about 1e-4 here; the tolerance is 1e-9.
    """
    v = variants.create("dmp_pp")
    demo = synthetic_demo(2)
    v.fit(demo)
    v.start(demo.y0, demo.goal, duration)
    states = [v.step(dt) for _ in range(round(1.4 * duration / dt))]
    t = np.array([st.t for st in states])
    s = np.array([st.s for st in states])
    before = t <= duration - 1e-9
    np.testing.assert_allclose(s[before], t[before] / duration, rtol=0, atol=1e-12)
    after = t >= duration + 1e-9
    x, _ = _tail(t[after] - duration, 1.0 / duration)
    assert x.max() > 1e-3 / duration  # the tail overshoots: the check is not vacuous
    np.testing.assert_allclose(s[after] - 1.0, x, rtol=0, atol=1e-9)
    # the same law with a 5 % different gain would not pass
    for d2, k2 in ((1.05 * D2, K2), (D2, 1.05 * K2)):
        disc = math.sqrt(d2 * d2 - 4.0 * k2)
        r1, r2 = (-d2 + disc) / 2.0, (-d2 - disc) / 2.0
        tau = t[after] - duration
        wrong = (np.exp(r1 * tau) - np.exp(r2 * tau)) / (duration * (r1 - r2))
        assert np.abs(wrong - x).max() > 1e-6
