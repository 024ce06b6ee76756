"""The peer libraries' primitives (``dmpbench[peers]``): registration, labels, agreement.

The tests that run a library are skipped, with the reason, when the ``peers``
extra is not installed (``pip install 'dmpbench[peers]'``); CI installs it.  The
conformance suite runs on every registered variant in ``tests/test_check.py``,
the peers included when installed (asserted here).

Independent agreement (docs/peers.md §3):

* Fig. 1: pydmps' ``DMPs_discrete`` scales its forcing term by ``g - y0`` like our
  classical ``dmp``, and overscales, freezes and mirrors as it does.
  movement_primitives' ``DMP`` adds its forcing term unscaled (no ``g - y0``
  factor), so it does none of the three: asserted as such.
* Every shipped paper demo, at its own endpoints: every DMP implementation
  reproduces it within :data:`PATH_TOL` of the motion and ends within
  :data:`END_TOL`; the measured spread is in docs/peers.md.
"""

from __future__ import annotations

import inspect
import subprocess
import sys
from types import ModuleType

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.metrics import registry as mreg
from dmpbench.scenarios import demos
from dmpbench.scenarios import scenario as sc
from dmpbench.variants import peers

from dmpbench import variants

REASON = f"the peers extra is not installed ({peers.INSTALL_HINT})"
#: Largest distance from the demo, relative to its size ``max ||y_d - y_d0||``, for every DMP.
PATH_TOL = 0.25
#: Largest final distance from the demo's goal, relative to its size.
END_TOL = 0.02
#: The paper demos (scenarios/data/paper_demos).
PAPER_DEMOS = ("same_start_goal", "demo_data1", "demo_data3", "comp_scalings", "vp")
#: Python code that makes the peer libraries unimportable (as without the extra).
BLOCK = (
    "import sys\n"
    "for m in ('movement_primitives', 'pydmps', 'pytransform3d'): sys.modules[m] = None\n"
)


@pytest.fixture(scope="module")
def mp() -> ModuleType:
    return pytest.importorskip("movement_primitives", reason=REASON)


@pytest.fixture(scope="module")
def pydmps() -> ModuleType:
    return pytest.importorskip("pydmps", reason=REASON)


def _run(code: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    return proc.stdout


# --------------------------------------------------------------------------- #
# without the extra (simulated by blocking the libraries' imports)
# --------------------------------------------------------------------------- #
def test_without_the_libraries_nothing_is_registered_and_list_says_how_to_get_them() -> None:
    out = _run(
        BLOCK + "from dmpbench import variants\n"
        "print(sorted(set(variants.available()) & {'mp_dmp', 'mp_promp', 'pydmps_dmp'}))\n"
        "from dmpbench.reports.cli import main\nmain(['list', 'variants'])\n"
    )
    assert out.startswith("[]\n")
    assert peers.INSTALL_HINT in out
    assert (
        "mp_cartesian_dmp, mp_cartesian_dmp@defaults, mp_dmp, mp_dmp@defaults, mp_promp, "
        "mp_promp@defaults, pydmps_dmp" in out
    )


def test_listing_the_variants_imports_no_library() -> None:
    out = _run(
        "import sys\nfrom dmpbench import variants\nvariants.available()\n"
        "print(sorted(m for m in ('movement_primitives', 'pydmps', 'pytransform3d') "
        "if m in sys.modules))\n"
    )
    assert out.strip() == "[]"


# --------------------------------------------------------------------------- #
# with the extra
# --------------------------------------------------------------------------- #
def test_every_adapter_is_registered_and_checked(mp: ModuleType, pydmps: ModuleType) -> None:
    """tests/test_check.py runs ``check_variant`` on every name of ``available()``."""
    assert {p.name for p in peers.PEERS} <= set(variants.available())


@pytest.mark.parametrize(
    ("name", "library"),
    [
        ("mp_dmp", "movement_primitives {} DMP"),
        ("mp_cartesian_dmp", "movement_primitives {} CartesianDMP"),
        ("mp_promp", "movement_primitives {} ProMP"),
        ("pydmps_dmp", "pydmps {} DMPs_discrete"),
    ],
)
def test_labels_name_the_library_and_its_version(
    mp: ModuleType, pydmps: ModuleType, name: str, library: str
) -> None:
    peer = next(p for p in peers.PEERS if p.name == name)
    assert variants.get(name).label == library.format(peers.library_version(peer.distribution))


def test_the_adapters_take_the_libraries_defaults(mp: ModuleType) -> None:
    from dmpbench.variants.peers import mp_cartesian_dmp, mp_dmp, mp_promp
    from movement_primitives.dmp import DMP, CartesianDMP
    from movement_primitives.promp import ProMP

    for cls, module in ((DMP, mp_dmp), (CartesianDMP, mp_cartesian_dmp), (ProMP, mp_promp)):
        default = inspect.signature(cls.__init__).parameters["n_weights_per_dim"].default
        assert module.LIBRARY_N_WEIGHTS == default, cls.__name__


def _fig1(scenario: str, variant: str) -> dict[str, float]:
    cell = run_cell(sc.get(scenario), variant)
    assert cell.status == "ok", cell.note
    names = ["amplitude_ratio", "motion_extent", "mirroring"]
    return {m: v for m, v, _ in mreg.evaluate(cell, names)}


@pytest.mark.parametrize("variant", ["dmp", "pydmps_dmp"])
def test_fig1_classically_scaled_dmps_overscale_freeze_and_mirror(
    pydmps: ModuleType, variant: str
) -> None:
    assert _fig1("close_endpoints", variant)["amplitude_ratio.overscaling"] > 500  # K_s ~ 1080
    assert _fig1("goal_at_start", variant)["motion_extent"] < 1e-12  # K_s = 0: frozen
    assert _fig1("mirroring", variant)["mirroring.corr"] < -0.9  # K_s ~ -1: mirrored


def test_fig1_movement_primitives_dmp_has_no_spatial_scaling(mp: ModuleType) -> None:
    """Its forcing term is not multiplied by ``g - y0``: the demo's force, added unchanged."""
    assert _fig1("close_endpoints", "mp_dmp")["amplitude_ratio.overscaling"] < 2
    assert _fig1("goal_at_start", "mp_dmp")["motion_extent"] > 0.1
    assert _fig1("mirroring", "mp_dmp")["mirroring.corr"] > 0.5


def _reproduction(variant: str, demo_name: str) -> tuple[float, float]:
    demo = demos.load(demo_name)
    size = float(np.max(np.linalg.norm(demo.y - demo.y[0], axis=1)))
    tr = variants.create(variant).fit(demo).rollout(demo.y0, demo.goal, demo.duration, 0.005)
    ref = np.column_stack(
        [np.interp(tr.t, demo.t - demo.t[0], demo.y[:, k]) for k in range(demo.n_dof)]
    )
    path = float(np.max(np.linalg.norm(tr.y - ref, axis=1))) / size
    return path, float(np.linalg.norm(tr.y[-1] - demo.goal)) / size


@pytest.mark.parametrize("demo_name", PAPER_DEMOS)
@pytest.mark.parametrize("variant", ["dmp", "mp_dmp", "pydmps_dmp"])
def test_every_dmp_reproduces_each_paper_demo_at_its_own_endpoints(
    mp: ModuleType, pydmps: ModuleType, variant: str, demo_name: str
) -> None:
    path, end = _reproduction(variant, demo_name)
    assert path < PATH_TOL, f"{variant} on {demo_name}: path {path:.1%} of the motion"
    assert end < END_TOL, f"{variant} on {demo_name}: ends {end:.2%} of the motion from g_d"


def test_promp_meets_via_points_by_conditioning(mp: ModuleType) -> None:
    cell = run_cell(sc.get("dynamic_via_points"), "mp_promp")
    assert cell.status == "ok", cell.note
    rows = {m: v for m, v, _ in mreg.evaluate(cell, ["via_point_error", "goal_error"])}
    assert rows["via_point_error.max"] < 1e-4
    assert rows["goal_error.position"] < 1e-6


def test_cartesian_dmp_runs_a_pose_scenario(mp: ModuleType) -> None:
    cell = run_cell(sc.get("pose_box_displaced"), "mp_cartesian_dmp")  # moving box, no via-points
    assert cell.status == "ok", cell.note
    assert cell.trajectory is not None
    q = cell.trajectory.y[:, 3:]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)
