"""The one compiler of the per-step work: numba's ``njit`` with the on-disk cache.

Every compiled building block of the variants (kernels, phase, recursive least
squares, the control cycles) is decorated with :func:`jit`, and nothing else
compiles.  The options are chosen for reproducible numerics and for cheap
starts (docs/performance.md):

* ``cache=True``: the machine code is written to disk on the first call and
  loaded from there by later processes, parallel sweep workers included.  The
  cache directory (:func:`cache_dir`) is named by a hash of the sources of the
  compiled functions (:func:`key_sources`), because numba checks only the time
  stamp of the file that defines a function, not of the files defining the
  functions it calls: after an edit of ``kernels.py`` the cycles of other modules
  would otherwise load stale code.  The cache is numba's, sealed
  (:mod:`dmpbench.variants.compiled.cache`): every file is verified against its SHA-256
  before it is loaded, and an entry that fails is recompiled, never run;
* ``fastmath=False``: no sum is reassociated and no multiply-add fused, so a
  compiled function gives the same bits on every CPU (the loops that must be fast
  are written as row updates, which vectorise without reassociation);
* ``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as numpy
  does, instead of raising (the callers validate their inputs first);
* ``nogil=True``: a compiled cycle releases the GIL (threaded sweeps).

Functions are compiled lazily, at their first call; every variant makes that
first call in ``fit``/``start``, so no measured step compiles.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba

from .cache import CacheReport, repair_cache, sealed_njit

F = TypeVar("F", bound=Callable[..., Any])

#: The options every compiled function of the package shares.
JIT_OPTIONS: dict[str, Any] = {
    "cache": True,
    "fastmath": False,
    "error_model": "numpy",
    "nogil": True,
}


#: Every function compiled by :func:`jit`, in definition order (for the tests that check
#: that no step compiles: their ``signatures`` do not grow after ``start``).
COMPILED: list[Any] = []


#: The modules outside ``variants/`` whose functions :func:`jit` compiles, relative to the
#: ``dmpbench`` package root (their sources are part of the cache key, :func:`key_sources`).
COMPILED_ELSEWHERE: tuple[str, ...] = ("metrics/similarity.py",)


def key_sources() -> list[Path]:
    """The files the cache directory's name hashes: ``variants/**/*.py`` and
    :data:`COMPILED_ELSEWHERE` (every module defining or calling a compiled function)."""
    variants = Path(__file__).parents[1]
    root = variants.parent
    return sorted(variants.rglob("*.py")) + [root / name for name in COMPILED_ELSEWHERE]


def sources_hash() -> str:
    """A hash of :func:`key_sources` (names and contents) and of numba's version."""
    h = hashlib.sha256(numba.__version__.encode())
    root = Path(__file__).parents[2]
    for path in key_sources():
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _writable(path: str) -> bool:
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def cache_dir() -> str | None:
    """Where the machine code is cached: ``<base>/dmpbench-<sources_hash()>``, or None.

    ``<base>`` is ``NUMBA_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/numba`` (default
    ``~/.cache/numba``); if that cannot be written, the system's temporary directory.
    None when neither can: the functions are then compiled in every process, not cached
    (numba's own fall-back, next to the sources, is not keyed by the sources' hash).
    """
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "numba",
    )
    for root in (base, os.path.join(tempfile.gettempdir(), "numba")):
        path = os.path.join(root, f"dmpbench-{_HASH}")
        if _writable(path):
            return path
    return None


_HASH = sources_hash()
_CACHE_DIR = cache_dir()


def active_cache_dir() -> str | None:
    """The cache directory this process's compiled functions use (:func:`cache_dir` at import)."""
    return _CACHE_DIR


def jit(func: F) -> F:
    """Compile ``func`` with :data:`JIT_OPTIONS` (nopython mode), cached in :func:`cache_dir`.

    The cache is sealed (:func:`dmpbench.variants.compiled.cache.sealed_njit`): machine code
    is loaded only after its file verifies, else recompiled.
    """
    compiled: F
    if _CACHE_DIR is None:
        compiled = numba.njit(**{**JIT_OPTIONS, "cache": False})(func)
    else:
        compiled = sealed_njit(func, _CACHE_DIR, JIT_OPTIONS)
    COMPILED.append(compiled)
    return compiled


def repair_active_cache() -> CacheReport | None:
    """Remove the damaged files of :func:`active_cache_dir` (None when nothing is cached).

    Every ``.nbi``/``.nbc`` file is verified (:func:`dmpbench.variants.compiled.cache.repair_cache`)
    and those that fail are removed, so their functions are compiled anew when next called.
    Call it before any compiled function of the process runs (``dmpbench compile`` does).
    """
    return None if _CACHE_DIR is None else repair_cache(_CACHE_DIR)
