"""dmpbench selects one set of OpenBLAS kernels, so the committed reports reproduce on any CPU."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from dmpbench import blas


def _python(code: str, **env: str) -> str:
    base = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    done = subprocess.run(
        [sys.executable, "-c", code], env={**base, **env}, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


needs_kernels = pytest.mark.skipif(
    not blas._NEEDED_FLAGS <= blas._cpu_flags(), reason="CPU without AVX2/FMA"
)


@needs_kernels
def test_importing_dmpbench_first_selects_the_pinned_kernels() -> None:
    code = "import dmpbench, numpy, os; from dmpbench import blas; print(blas.kernels())"
    assert _python(code).lower() == blas.CORETYPE.lower()


@needs_kernels
def test_the_tests_run_with_the_pinned_kernels() -> None:
    """pytest imports dmpbench (tests/conftest.py) before numpy loads OpenBLAS."""
    import numpy  # noqa: F401

    if os.environ.get("OPENBLAS_CORETYPE", blas.CORETYPE) != blas.CORETYPE:
        pytest.skip("OPENBLAS_CORETYPE set by the caller")
    assert blas.kernels().lower() == blas.CORETYPE.lower()


def test_a_choice_made_by_the_caller_is_kept() -> None:
    code = "import dmpbench, os; print(os.environ['OPENBLAS_CORETYPE'])"
    assert _python(code, OPENBLAS_CORETYPE="Prescott") == "Prescott"


def test_nothing_changes_once_numpy_is_loaded() -> None:
    code = "import numpy, dmpbench, os; print(os.environ.get('OPENBLAS_CORETYPE', '-'))"
    assert _python(code) == "-"
