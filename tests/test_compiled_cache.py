"""The sealed machine-code cache (variants/compiled/cache.py): it never crashes and never lies.

A damaged cache file (truncated, emptied, one bit flipped, written by two processes at
once) must be detected before numba loads it, recompiled with one warning naming the
entry point, and repaired by ``dmpbench compile``; commands that compile nothing load no
machine code.  Every test works on a private copy of the cache (``NUMBA_CACHE_DIR`` in a
temporary directory), never on the one the other tests use.
"""

from __future__ import annotations

import importlib.util
import json
import os
import random
import shutil
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from dmpbench.variants.compiled import cache as jit_cache
from dmpbench.variants.compiled import jit
from dmpbench.variants.compiled.cache import (
    MAGIC,
    CompiledCacheWarning,
    DamagedCacheFile,
    seal,
    sealed_njit,
    unseal,
    verify_cache,
)
from dmpbench.variants.compiled.jit import JIT_OPTIONS
from hypothesis import given
from hypothesis import strategies as st
from numba.core.caching import _CacheLocator

REPO = Path(__file__).resolve().parent.parent
CACHE = jit.active_cache_dir()
needs_cache = pytest.mark.skipif(CACHE is None, reason="no writable cache directory")


def _private_cache(tmp_path: Path) -> Path:
    """A copy of this checkout's part of the cache, as ``NUMBA_CACHE_DIR`` (its root).

    numba keeps one sub-directory per source folder (named after its absolute path), so
    only the folders of this checkout's compiled sources are copied: other tests compile
    copies of the package elsewhere into the same cache.
    """
    assert CACHE is not None
    root = tmp_path / "numba"
    target = root / Path(CACHE).name
    for folder in sorted({source.parent for source in jit.key_sources()}):
        sub = _CacheLocator.get_suitable_cache_subpath(str(folder / "x.py"))
        if (Path(CACHE) / sub).is_dir():
            shutil.copytree(Path(CACHE) / sub, target / sub)
    return root


def _files(root: Path, pattern: str) -> list[Path]:
    return sorted(root.rglob(pattern))


def _run(code: str, cache_root: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_root), "PYTHONWARNINGS": "default"}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), *args],
        env=env,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )


def _dmpbench(cache_root: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    return _run(
        "import sys; from dmpbench.reports.cli import main; sys.exit(main())", cache_root, *argv
    )


#: Runs a few compiled quaternion functions and prints their results as JSON.
QUATERNION_SCRIPT = """
    import json
    import numpy as np
    from dmpbench.variants.core import quaternion as qt
    r = np.linspace(-1.0, 1.0, 12).reshape(4, 3)
    q = qt.exp(r)
    out = {"exp": q, "product": qt.product(q, q[::-1]), "logdiff": qt.logdiff(q, q[::-1])}
    print(json.dumps({k: np.asarray(v).tolist() for k, v in out.items()}))
"""


#: The compiled maps behind the row loop that :data:`QUATERNION_SCRIPT` runs.
QUATERNION_MAPS = (
    "quaternion_maps.q_exp",
    "quaternion_maps.q_product",
    "quaternion_maps.q_logdiff",
)


def _quaternion_reference() -> dict[str, list[Any]]:
    from dmpbench.variants.core import quaternion as qt

    r = np.linspace(-1.0, 1.0, 12).reshape(4, 3)
    q = qt.exp(r)
    out = {"exp": q, "product": qt.product(q, q[::-1]), "logdiff": qt.logdiff(q, q[::-1])}
    return {k: np.asarray(v).tolist() for k, v in out.items()}


# --------------------------------------------------------------------------- #
# the seal
# --------------------------------------------------------------------------- #
@given(payload=st.binary(max_size=200), data=st.data())
def test_a_sealed_file_changed_anywhere_does_not_verify(payload: bytes, data: Any) -> None:
    """Any flipped bit or truncation of a sealed file is refused by ``unseal``."""
    blob = seal(payload)
    assert unseal(blob, "f") == payload
    bit = data.draw(st.integers(0, 8 * len(blob) - 1))
    flipped = bytearray(blob)
    flipped[bit // 8] ^= 1 << (bit % 8)
    cut = data.draw(st.integers(0, len(blob) - 1))
    for damaged in (bytes(flipped), blob[:cut]):
        with pytest.raises(DamagedCacheFile):
            unseal(damaged, "f")


@needs_cache
def test_the_installed_cache_is_sealed() -> None:
    """The functions of the package write sealed files (the cache they load verifies)."""
    report = verify_cache(CACHE)  # type: ignore[arg-type]
    assert report.checked > 0
    assert report.damaged == ()
    some = _files(Path(CACHE), "*.nbc")[0]  # type: ignore[arg-type]
    assert some.read_bytes().startswith(MAGIC)


# --------------------------------------------------------------------------- #
# the reproductions
# --------------------------------------------------------------------------- #
#: Runs ``dmpbench ARGS`` and prints the compiled functions whose code was loaded or compiled.
TRACED_MAIN = """
    import contextlib, io, json, sys
    import numba.core.dispatcher as d
    loaded = []
    compile = d.Dispatcher.compile
    def traced(self, sig):
        loaded.append(self.py_func.__qualname__)
        return compile(self, sig)
    d.Dispatcher.compile = traced
    from dmpbench.reports.cli import main
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(sys.argv[1:])
        except SystemExit as exc:
            code = exc.code
    print(json.dumps({"code": code, "loaded": loaded}))
"""


@needs_cache
def test_help_loads_no_machine_code_with_truncated_index_files(tmp_path: Path) -> None:
    """Every ``.nbi`` cut to 20 bytes: ``dmpbench --help`` (and a subcommand's) still work,
    and load no compiled function at all (it used to raise ``UnpicklingError``)."""
    root = _private_cache(tmp_path)
    for index in _files(root, "*.nbi"):
        index.write_bytes(index.read_bytes()[:20])
    for argv in (["--help"], ["run", "--help"], ["compile", "--help"]):
        done = _run(TRACED_MAIN, root, *argv)
        assert done.returncode == 0, done.stderr
        result = json.loads(done.stdout.splitlines()[-1])
        assert result == {"code": 0, "loaded": []}, argv


@needs_cache
def test_compile_repairs_truncated_index_files(tmp_path: Path) -> None:
    """``dmpbench compile`` over truncated ``.nbi`` files: removes them, recompiles, exits 0
    and leaves a cache that verifies (it used to raise ``UnpicklingError``)."""
    root = _private_cache(tmp_path)
    # maps that the pose cells of `dmpbench compile` run, so compile must write them again
    # (other tests may have cached more maps, which compile need not recompile)
    cut = [
        i
        for f in ("quaternion_rows._apply_rows", *QUATERNION_MAPS)
        for i in _files(root, f"{f}-*.nbi")
    ]
    assert len(cut) >= 4
    for index in cut:
        index.write_bytes(index.read_bytes()[:20])
    done = _dmpbench(root, "compile")
    assert done.returncode == 0, done.stderr
    removed = [line for line in done.stdout.splitlines() if "removed a damaged cache file" in line]
    assert len(removed) == len(cut)
    assert all(any(str(p) in line for line in removed) for p in cut)
    assert "Error" not in done.stderr
    assert "CompiledCacheWarning" not in done.stderr  # removed before any code was loaded
    assert verify_cache(root).damaged == ()
    assert all(p.exists() for p in cut)  # recompiled and saved again


@needs_cache
def test_empty_data_files_are_recompiled_with_one_warning(tmp_path: Path) -> None:
    """Zero-length ``.nbc`` files of several functions: the process warns once, naming
    the first entry point, computes the same numbers, and rewrites them (it used to
    raise ``EOFError``)."""
    root = _private_cache(tmp_path)
    # every data file of each function: a cache may hold code for two CPUs (this machine's and
    # the benchmarks' haswell), and only the process's own are loaded, hence rewritten
    groups = [_files(root, f"{f}-*.nbc") for f in ("quaternion_rows._apply_rows", *QUATERNION_MAPS)]
    emptied = [data for group in groups for data in group]
    for data in emptied:
        data.write_bytes(b"")
    done = _run(QUATERNION_SCRIPT, root)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == _quaternion_reference()
    warned = [line for line in done.stderr.splitlines() if "CompiledCacheWarning" in line]
    assert len(warned) == 1, done.stderr
    entry = "dmpbench.variants.compiled.quaternion_rows._apply_rows"
    assert entry in warned[0] and "is empty" in warned[0]
    assert all(any(d.stat().st_size > 0 for d in group) for group in groups)
    still_empty = {d for d in emptied if d.stat().st_size == 0}
    assert {Path(d.path) for d in verify_cache(root).damaged} == still_empty
    if all(len(group) == 1 for group in groups):  # one CPU's code (CI): all rewritten
        assert not still_empty


#: Runs the place-in-box cell (Figs. 3-4) with DMP++ and prints its final position.
FIG3_SCRIPT = """
    import json
    from dmpbench.engine.cell import run_cell
    from dmpbench.scenarios.scenario import get
    cell = run_cell(get("dynamic_via_points"), "dmp_pp")
    print(json.dumps({"status": cell.status, "final": cell.trajectory.y[-1].tolist()}))
"""


@needs_cache
def test_a_flipped_bit_in_the_dmp_pp_cycle_is_recompiled_not_run(tmp_path: Path) -> None:
    """One bit flipped in the middle of the DMP++ cycle's machine code: detected, named,
    recompiled; the Figs. 3-4 cell ends where a clean run ends, bit for bit (before, the
    changed code ran: a flipped constant moved the final position by about 1.4)."""
    from dmpbench.engine.cell import run_cell
    from dmpbench.scenarios.scenario import get

    clean = run_cell(get("dynamic_via_points"), "dmp_pp")
    root = _private_cache(tmp_path)
    # one data file per CPU target compiled into this cache (a developer's cache may also
    # hold the instruction gate's haswell code): flip each, the process loads one of them
    cycles = _files(root, "dmp_pp_cycle.online_cycle-*.nbc")
    assert cycles
    for cycle in cycles:
        blob = bytearray(cycle.read_bytes())
        blob[len(blob) // 2] ^= 0x10
        cycle.write_bytes(bytes(blob))
    done = _run(FIG3_SCRIPT, root)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    assert result == {"status": "ok", "final": clean.trajectory.y[-1].tolist()}  # type: ignore[union-attr]
    warned = [line for line in done.stderr.splitlines() if "CompiledCacheWarning" in line]
    assert len(warned) == 1, done.stderr
    assert "dmp_pp_cycle.online_cycle" in warned[0] and "checksum" in warned[0]
    assert len(verify_cache(root).damaged) == len(cycles) - 1  # the other targets' copies


# --------------------------------------------------------------------------- #
# concurrency and fault injection
# --------------------------------------------------------------------------- #
def test_two_processes_compiling_into_one_empty_cache(tmp_path: Path) -> None:
    """Two processes compile the same functions into one empty cache at once: both get
    the right numbers, the cache verifies, and a third process loads it (no compile)."""
    root = tmp_path / "numba"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(root)}
    script = textwrap.dedent(QUATERNION_SCRIPT)
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", script], env=env, stdout=subprocess.PIPE, text=True, cwd=REPO
        )
        for _ in range(2)
    ]
    outputs = [p.communicate(timeout=600)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    want = _quaternion_reference()
    assert [json.loads(out) for out in outputs] == [want, want]
    report = verify_cache(root)
    assert report.checked > 0 and report.damaged == ()
    hits = (
        QUATERNION_SCRIPT
        + """
    from dmpbench.variants.compiled.jit import COMPILED
    print(sum(sum(f.stats.cache_misses.values()) for f in COMPILED))
    """
    )
    done = _run(hits, root)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[0]) == want
    assert done.stdout.splitlines()[1] == "0"  # everything loaded from the cache


SMALL_FUNCTIONS = """
import numpy as np


def scale(x, a):
    return a * x


def poly(x):
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = 1.0 + x[i] * (0.5 - 0.25 * x[i])
    return out


def norm(x):
    s = 0.0
    for v in x:
        s += v * v
    return np.sqrt(s)
"""


def _small_module(tmp_path: Path, name: str, monkeypatch: pytest.MonkeyPatch) -> Any:
    """:data:`SMALL_FUNCTIONS` as the importable module ``name`` (numba's cached code
    refers to its module by name)."""
    (tmp_path / f"{name}.py").write_text(SMALL_FUNCTIONS)
    monkeypatch.syspath_prepend(str(tmp_path))
    return importlib.import_module(name)


def _compiled_small(module: Any, cache: Path) -> list[Any]:
    """Fresh dispatchers (nothing loaded yet) of the functions of :func:`_small_module`."""
    return [
        sealed_njit(getattr(module, n), str(cache), JIT_OPTIONS) for n in ("scale", "poly", "norm")
    ]


def _small_results(functions: list[Any]) -> list[list[float]]:
    scale, poly, norm = functions
    x = np.linspace(-2.0, 3.0, 7)
    return [scale(x, 1.5).tolist(), poly(x).tolist(), [float(norm(x))]]


def test_random_damage_is_always_recompiled_never_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """20 rounds (fixed seed): one random cache file of a few compiled functions gets a
    bit flipped or is truncated; a fresh load must name that file and recompute the clean
    numbers, and leave a cache that verifies."""
    module = _small_module(tmp_path, "cached_small_faults", monkeypatch)
    clean_cache = tmp_path / "clean"
    want = _small_results(_compiled_small(module, clean_cache))
    monkeypatch.setattr(jit_cache, "DISCARDED", [])
    reloaded = _compiled_small(module, clean_cache)
    assert _small_results(reloaded) == want
    assert [sum(f.stats.cache_hits.values()) for f in reloaded] == [1, 1, 1]
    assert jit_cache.DISCARDED == []
    rng = random.Random(20261217)
    kinds = set()
    for round_ in range(20):
        cache = tmp_path / f"round{round_}"
        shutil.copytree(clean_cache, cache)
        victim = rng.choice(_files(cache, "*.nb[ic]"))
        blob = bytearray(victim.read_bytes())
        if rng.random() < 0.5:
            bit = rng.randrange(8 * len(blob))
            blob[bit // 8] ^= 1 << (bit % 8)
            how = f"bit {bit} flipped"
        else:
            blob = blob[: rng.randrange(len(blob))]
            how = f"cut to {len(blob)} bytes"
        kinds.add((victim.suffix, how.split()[0]))
        victim.write_bytes(bytes(blob))
        monkeypatch.setattr(jit_cache, "DISCARDED", [])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            got = _small_results(_compiled_small(module, cache))
        assert got == want, (victim.name, how)
        assert [str(d.path) for d in jit_cache.DISCARDED] == [str(victim)], (
            victim.name,
            how,
            [str(d) for d in jit_cache.DISCARDED],
        )
        assert len([w for w in caught if w.category is CompiledCacheWarning]) == 1
        assert verify_cache(cache).damaged == (), (victim.name, how)
        shutil.rmtree(cache)
    # the seed reaches index and data files, flipped and cut
    assert kinds == {(".nbi", "bit"), (".nbi", "cut"), (".nbc", "bit"), (".nbc", "cut")}


def test_repair_removes_exactly_the_damaged_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``repair_cache`` removes the files that fail verification and keeps the others."""
    cache = tmp_path / "cache"
    _small_results(
        _compiled_small(_small_module(tmp_path, "cached_small_repair", monkeypatch), cache)
    )
    files = _files(cache, "*.nb[ic]")
    files[0].write_bytes(files[0].read_bytes()[:-1])
    files[-1].write_bytes(b"")
    report = jit_cache.repair_cache(cache)
    assert sorted(d.path for d in report.damaged) == sorted([str(files[0]), str(files[-1])])
    assert _files(cache, "*.nb[ic]") == files[1:-1]
    assert verify_cache(cache).damaged == ()
