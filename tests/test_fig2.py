"""Fig. 2: DMP++, DMP, DMP-rot and DMP-bio+ on the 3-D demo, targets (a)-(d).

Scenario data: docs/method-scenarios.md §2.

DMP++ outputs its init-batch reference at ``s = t/T`` (``execution="reference"``);
the baselines roll out with Euler at dt = 0.005 over [0, T], no tail.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import FIXED_DURATION, Trajectory

from dmpbench import variants
from tests._demo_shapes import chord_excursion

DT = 0.005
DELTAS = {
    "a": (-0.5, 0.6, 0.0),
    "b": (-0.4, -0.2, 0.0),
    "c": (-1.2, 0.6, -0.3),
    "d": (0.1, -0.3, 0.3),
}
#: docs/method-scenarios.md §2 table
CLASSICAL_KS = {
    "a": (0.167, 2.000, 1.000),
    "b": (0.333, 0.667, 1.000),
    "c": (-1.000, 2.000, 0.250),
    "d": (1.167, 0.500, 1.750),
}
RATIO = {"a": 1.353, "b": 0.640, "c": 1.434, "d": 1.103}
DMP_PP_ZMAX = {"a": 0.2028, "b": 0.2028, "c": 0.051, "d": 0.359}  # (re-impl.)
METHODS = ("dmp_pp", "dmp", "dmp_rot", "dmp_bio_plus")


@pytest.fixture(scope="module")
def fig2(demo_3d) -> dict[tuple[str, str], tuple[Trajectory, variants.Variant]]:
    models = {
        "dmp_pp": variants.create("dmp_pp", execution="reference"),
        "dmp": variants.create("dmp"),
        "dmp_rot": variants.create("dmp_rot"),
        "dmp_bio_plus": variants.create("dmp_bio_plus"),
    }
    out = {}
    T = demo_3d.duration
    for name, model in models.items():
        model.fit(demo_3d)
        for case, delta in DELTAS.items():
            g = demo_3d.goal + np.array(delta)
            tr = model.rollout(demo_3d.y0, g, T, DT, stopping=FIXED_DURATION)
            out[name, case] = (tr, np.array(model.Ks_).copy())
    return out


def z_excursion(y: np.ndarray, y0: np.ndarray) -> float:
    return float(y[:, 2].max() - y0[2])


@pytest.mark.parametrize("case", sorted(DELTAS))
def test_scale_factors_of_the_table(fig2, demo_3d, case: str) -> None:
    _, Ks = fig2["dmp", case]
    np.testing.assert_allclose(np.diag(Ks), CLASSICAL_KS[case], atol=5e-4)
    np.testing.assert_allclose(Ks, np.diag(np.diag(Ks)))
    x_d = demo_3d.goal - demo_3d.y0
    x = x_d + np.array(DELTAS[case])
    for name in ("dmp_rot", "dmp_bio_plus"):
        _, Ks = fig2[name, case]
        ratio = np.cbrt(np.linalg.det(Ks))
        assert ratio == pytest.approx(RATIO[case], abs=5e-4)
        np.testing.assert_allclose((Ks / ratio) @ (Ks / ratio).T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(Ks @ x_d, x, atol=1e-12)


@pytest.mark.parametrize("case", sorted(DELTAS))
def test_all_start_at_y0_and_end_near_g(fig2, demo_3d, case: str) -> None:
    g = demo_3d.goal + np.array(DELTAS[case])
    for name in METHODS:
        tr, _ = fig2[name, case]
        assert tr.t[-1] == pytest.approx(demo_3d.duration)
        np.testing.assert_allclose(tr.y[0], demo_3d.y0, atol=1e-15)
        err = np.linalg.norm(tr.y[-1] - g)
        assert err < (1e-6 if name == "dmp_pp" else 1e-3), name  # finite rollout: near, not at


@pytest.mark.parametrize(("case", "grows"), [("a", True), ("b", False)])
def test_ab_rot_and_bio_scale_the_whole_path(fig2, demo_3d, case: str, grows: bool) -> None:
    """(a)/(b): the path is rotated and scaled by 1.353 / 0.640; z-excursion and speed follow."""
    g = demo_3d.goal + np.array(DELTAS[case])
    demo_chord = chord_excursion(demo_3d.y, demo_3d.y0, demo_3d.goal)
    demo_z = z_excursion(demo_3d.y, demo_3d.y0)
    demo_speed = np.linalg.norm(demo_3d.dy, axis=1).max()
    demo_zacc = np.abs(demo_3d.ddy[:, 2]).max()
    for name in ("dmp_rot", "dmp_bio_plus"):
        tr, _ = fig2[name, case]
        # rotation-invariant size of the excursion: scaled by exactly the ratio
        chord = chord_excursion(tr.y, demo_3d.y0, g) / demo_chord
        assert chord == pytest.approx(RATIO[case], rel=0.01), name
        speed = np.linalg.norm(tr.dy, axis=1).max() / demo_speed
        assert speed == pytest.approx(RATIO[case], rel=0.02), name
        # the z-excursion (and z acceleration) is magnified in (a), shrunk in (b); the rotation
        # tilts the path, so its z share is not exactly the ratio (1.24-1.30 / 0.61-0.70)
        z = z_excursion(tr.y, demo_3d.y0) / demo_z
        zacc = np.abs(tr.ddy[:, 2]).max() / demo_zacc
        if grows:
            assert z > 1.2 and zacc > 1.2, (name, z, zacc)
        else:
            assert z < 0.75 and zacc < 0.75, (name, z, zacc)


@pytest.mark.parametrize("case", ["a", "b"])
def test_ab_dmp_and_dmp_pp_keep_the_demo_z(fig2, demo_3d, case: str) -> None:
    demo_z = z_excursion(demo_3d.y, demo_3d.y0)
    for name in ("dmp", "dmp_pp"):
        tr, _ = fig2[name, case]
        assert z_excursion(tr.y, demo_3d.y0) / demo_z == pytest.approx(1.0, abs=0.01), name
    # DMP++'s z velocity and acceleration coincide with the demo's
    tr, _ = fig2["dmp_pp", case]
    u = tr.t / demo_3d.duration
    for d_tr, d_demo in ((tr.dy, demo_3d.dy), (tr.ddy, demo_3d.ddy)):
        ref = np.interp(u, demo_3d.phase, d_demo[:, 2])
        assert np.abs(d_tr[:, 2] - ref).max() < 0.05 * np.abs(d_demo[:, 2]).max()


def test_dmp_pp_z_max_matches_reimplementation(fig2) -> None:
    for case, expected in DMP_PP_ZMAX.items():
        tr, _ = fig2["dmp_pp", case]
        assert tr.y[:, 2].max() == pytest.approx(expected, rel=0.03), case


def test_cd_classical_drawbacks(fig2, demo_3d) -> None:
    """(c): x mirrored (K_s,x = -1), y stretched 2x, z-excursion 0.25; (d): z-excursion 1.75."""
    y0 = demo_3d.y0
    tr, _ = fig2["dmp", "c"]
    mirrored = y0[0] - (np.interp(tr.t / demo_3d.duration, demo_3d.phase, demo_3d.y[:, 0]) - y0[0])
    assert np.abs(tr.y[:, 0] - mirrored).max() < 0.01
    demo_z = z_excursion(demo_3d.y, y0)
    assert z_excursion(tr.y, y0) / demo_z == pytest.approx(0.25, abs=0.01)
    tr, _ = fig2["dmp", "d"]
    assert z_excursion(tr.y, y0) / demo_z == pytest.approx(1.75, abs=0.01)
    # DMP-rot and DMP-bio+ never mirror: their K_s are positive multiples of rotations
    for name in ("dmp_rot", "dmp_bio_plus"):
        for case in DELTAS:
            assert np.linalg.det(fig2[name, case][1]) > 0


def test_bio_plus_acceleration_is_jerky(fig2) -> None:
    """Footnote 6: the mollifier forcing term makes DMP-bio+'s acceleration visibly rougher."""
    for case in DELTAS:
        jerk = {
            name: np.abs(np.diff(fig2[name, case][0].ddy[:, 2])).max() / DT
            for name in ("dmp_rot", "dmp_bio_plus")
        }
        assert jerk["dmp_bio_plus"] > 2.0 * jerk["dmp_rot"], (case, jerk)
