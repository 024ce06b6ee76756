"""Shared fixtures: the shipped paper demos and small synthetic demos."""

from __future__ import annotations

import os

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
