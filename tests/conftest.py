"""Shared fixtures: the shipped paper demos and small synthetic demos."""

from __future__ import annotations

import os

# isort: off
import dmpbench  # noqa: F401  (first: it pins the BLAS kernels before numpy loads them)

# isort: on
import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants import Demo
from hypothesis import settings

# CI (CI=true) runs the property tests on a fixed, reproducible set of examples;
# locally each run draws new ones and can find new counterexamples.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")

os.environ.setdefault("MPLBACKEND", "Agg")

# Under pytest-xdist, one BLAS thread per worker (as for the sweep's workers, and as the
# ``dmpbench`` command sets for itself, reports/cli): the variants work on tiny matrices,
# and the workers' BLAS threads would oversubscribe the cores (a 2x2 ``expm`` measured ~50x
# slower on the loaded 2-core machine).  Set here for this process (numpy is already imported)
# and in the environment for the tests' subprocesses; a value the user exported wins.  Not for
# the benchmarks (tests/benchmarks, never run under xdist): they time the default.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
if os.environ.get("PYTEST_XDIST_WORKER") and not any(v in os.environ for v in _BLAS_THREADS):
    from threadpoolctl import threadpool_limits

    os.environ.update(dict.fromkeys(_BLAS_THREADS, "1"))
    threadpool_limits(limits=1)


@pytest.fixture(autouse=True)
def _forget_plugin_registrations():
    """Undo, after each test, the variants and metrics it registered, replaced and left.

    ``dmpbench --plugin FILE`` run in-process registers the file's variants and metrics for
    the rest of the process; without this, a later test on the same worker that uses "every
    registered variant" or metric would see them.  What was registered at import or by a
    wider-scoped fixture is registered before the test and kept.  Scenarios are left: their
    registry also fills lazily from the LASA grid, which must not be undone.
    """
    from dmpbench.metrics.registry import METRICS
    from dmpbench.variants.registry import VARIANTS

    before = [(reg.entries, dict(reg.entries)) for reg in (VARIANTS, METRICS)]
    yield
    for live, kept in before:
        if list(live.items()) != list(kept.items()):  # the same objects in the same order
            live.clear()
            live.update(kept)


#: Session fixtures too expensive to compute on more than one pytest-xdist worker.
SHARED_SESSION_FIXTURES = ("paper_run",)


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook reads the groups (xdist < 3.9)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``make test``: ``-n auto --dist loadgroup``), run the tests that
    share an expensive fixture on one worker, so that it is computed once, as in a serial run.

    A test using a fixture of :data:`SHARED_SESSION_FIXTURES` (directly or through another
    fixture) joins that fixture's group; one using a module-scoped fixture joins its module's
    group.  Every other test is scheduled on its own.  An explicit ``xdist_group`` mark wins.
    """
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        if item.get_closest_marker("xdist_group") is not None:
            continue
        info = getattr(item, "_fixtureinfo", None)
        defs = info.name2fixturedefs if info is not None else {}
        names = getattr(item, "fixturenames", ())
        shared = [name for name in SHARED_SESSION_FIXTURES if name in names]
        if shared:
            group = shared[0]
        elif any(d and d[-1].scope == "module" for d in defs.values()):
            group = item.nodeid.split("::", 1)[0]
        else:
            continue
        item.add_marker(pytest.mark.xdist_group(group))


@pytest.fixture(scope="session")
def demo_1d() -> Demo:
    """Fig. 1b/1c demo (1 DoF)."""
    return demos.load("demo_data1")


@pytest.fixture(scope="session")
def demo_close() -> Demo:
    """Fig. 1a demo whose start and end nearly coincide."""
    return demos.load("same_start_goal")


@pytest.fixture(scope="session")
def demo_3d() -> Demo:
    """Fig. 2 demo (3 DoF)."""
    return demos.load("comp_scalings")


@pytest.fixture(scope="session")
def demo_vp() -> Demo:
    """Figs. 3-4 demo (2 DoF, T = 6 s)."""
    return demos.load("vp")


@pytest.fixture(scope="session")
def demo_synthetic_2d() -> Demo:
    """A smooth 2-D arc, 2 s long."""
    t = np.linspace(0.0, 2.0, 401)
    u = t / 2.0
    y = np.column_stack([u**2 * (3 - 2 * u), 0.3 * np.sin(np.pi * u)])
    return Demo(t, y)


@pytest.fixture(scope="session")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    """The ``paper`` suite with every variant, run once per session by ``dmpbench reproduce``.

    Returns ``(run_dir, report_dir)``: the kept raw run (results.csv, trajectories,
    cell records, meta.json) and the generated report.
    """
    from dmpbench.reports.cli import main

    base = tmp_path_factory.mktemp("paper")
    run_dir, report_dir = base / "run", base / "report"
    code = main(["reproduce", "--out", str(report_dir), "--keep-run", str(run_dir), "--quiet"])
    assert code == 0, "dmpbench reproduce failed"
    return run_dir, report_dir
