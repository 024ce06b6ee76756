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


@needs_kernels
def test_numpy_imported_first_is_said_not_silent() -> None:
    """A process whose OpenBLAS chose other kernels says so, naming the cause and the remedy."""
    code = (
        "import numpy; import dmpbench; from dmpbench import blas; "
        "print(blas.kernels()); print(blas.mismatch())"
    )
    found, note = _python(code).splitlines()
    if found.lower() == blas.CORETYPE.lower():
        assert note == "None"  # this CPU's own choice is the pinned one
    else:
        assert "numpy was imported before dmpbench" in note and found in note
        assert f"OPENBLAS_CORETYPE={blas.CORETYPE}" in note


def test_the_pinned_kernels_have_no_mismatch(monkeypatch) -> None:
    monkeypatch.setattr(blas, "kernels", lambda: "Haswell")
    assert blas.mismatch() is None
    monkeypatch.setattr(blas, "kernels", lambda: "unknown")
    assert blas.mismatch() is None
    monkeypatch.setattr(blas, "kernels", lambda: "SkylakeX")
    monkeypatch.setenv("OPENBLAS_CORETYPE", "SkylakeX")
    assert "OPENBLAS_CORETYPE=SkylakeX" in (blas.mismatch() or "")


def test_a_sweep_with_other_kernels_warns_before_it_runs(monkeypatch, tmp_path, capsys) -> None:
    from dmpbench.reports.cli import main

    monkeypatch.setattr(blas, "kernels", lambda: "SkylakeX")
    out = tmp_path / "run"
    code = main(["run", "--scenario", "close_endpoints", "--variant", "dmp", "--out", str(out)])
    assert code == 0
    err = capsys.readouterr().err
    assert "warning: OpenBLAS uses its SkylakeX kernels, not Haswell" in err


def test_a_cpu_without_the_instructions_is_named_as_the_cause(monkeypatch) -> None:
    monkeypatch.setattr(blas, "kernels", lambda: "Prescott")
    monkeypatch.setattr(blas, "_cpu_flags", lambda: frozenset({"sse2"}))
    note = blas.mismatch() or ""
    assert "this CPU lacks avx2/fma" in note and "import dmpbench before numpy" not in note
