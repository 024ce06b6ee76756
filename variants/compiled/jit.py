"""The one compiler of the per-step work: numba's ``njit`` with the on-disk cache.

Every compiled building block of the variants (kernels, phase, recursive least
squares, the control cycles) is decorated with :func:`jit`, and nothing else
compiles.  The options are chosen for reproducible numerics and for cheap
starts (docs/performance.md):

* ``cache=True``: the machine code is written to disk on the first call and
  loaded from there by later processes, parallel sweep workers included.  The
  cache directory (:func:`cache_dir`) is named by a hash of the compiled sources
  (:func:`key_sources`: the modules of this package), because numba checks only the
  time stamp of the file that defines a function, not of the files defining the
  functions it calls: after an edit of ``basis.py`` the cycles of other modules
  would otherwise load stale code.  The Python shells are not in the key, so an edit
  of them (a docstring of ``core/kernels.py``) keeps the machine code.  The cache is numba's, sealed
  (:mod:`dmpbench.variants.compiled.cache`): every file is verified against its SHA-256
  before it is loaded, and an entry that fails is recompiled, never run;
* ``fastmath=False``: no sum is reassociated and no multiply-add fused, so a
  compiled function gives the same bits on every CPU (the loops that must be fast
  are written as row updates, which vectorise without reassociation);
* ``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as numpy
  does, instead of raising (the callers validate their inputs first);
* ``nogil=True``: a compiled cycle releases the GIL (threaded sweeps), except the
  per-step entry points of the classical family and VMP, compiled with
  ``jit(nogil=False)``: their machine code runs about 2,500 instructions, and releasing
  and retaking the GIL around it costs a large share of that (docs/performance.md §4).

Functions are compiled lazily, at their first call; every variant makes that
first call in ``fit``/``start``, so no measured step compiles.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, overload

import numba

from .cache import MAGIC, CacheReport, repair_cache, sealed_njit
from .entry_points import register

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


#: Modules of this package that hold no compiled code: the compiler (its options are hashed
#: as values, :data:`JIT_OPTIONS`), the sealed cache (its format as :data:`~.cache.MAGIC`),
#: the registry of entry points and the package's docstring.  Every other module of the
#: package is a compiled source.
INFRASTRUCTURE: tuple[str, ...] = ("__init__.py", "cache.py", "entry_points.py", "jit.py")


def key_sources(root: Path | None = None) -> list[Path]:
    """The compiled sources: every module of ``variants/compiled`` but :data:`INFRASTRUCTURE`.

    ``root`` is the ``dmpbench`` package root (default: this installation's).  The Python
    shells that call the compiled code (``variants/core``, the variants, the metrics) are
    not sources of the key: editing them leaves the machine code valid.
    """
    root = Path(__file__).parents[2] if root is None else root
    package = root / "variants" / "compiled"
    own = [
        p for p in package.rglob("*.py") if p.relative_to(package).as_posix() not in INFRASTRUCTURE
    ]
    return sorted(own)


def sources_hash(root: Path | None = None) -> str:
    """A hash of :func:`key_sources` (names and contents), numba's version, the options
    (:data:`JIT_OPTIONS`) and the cache's file format (:data:`~.cache.MAGIC`)."""
    root = Path(__file__).parents[2] if root is None else root
    h = hashlib.sha256(numba.__version__.encode())
    h.update(repr(sorted(JIT_OPTIONS.items())).encode())
    h.update(MAGIC)
    for path in key_sources(root):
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


@overload
def jit(
    func: F, *, signatures: tuple[str, ...] = (), nogil: bool = True, inline: bool = False
) -> F: ...
@overload
def jit(
    *, signatures: tuple[str, ...] = (), nogil: bool = True, inline: bool = False
) -> Callable[[F], F]: ...
def jit(
    func: F | None = None,
    *,
    signatures: tuple[str, ...] = (),
    nogil: bool = True,
    inline: bool = False,
) -> F | Callable[[F], F]:
    """Compile ``func`` with :data:`JIT_OPTIONS` (nopython mode), cached in :func:`cache_dir`.

    The cache is sealed (:func:`dmpbench.variants.compiled.cache.sealed_njit`): machine code
    is loaded only after its file verifies, else recompiled.  ``@jit(signatures=...)``
    makes the function an entry point (:mod:`.entry_points`): called from Python with
    arguments of those types; a plain ``@jit`` function is called from compiled code only.
    ``nogil=False`` keeps the GIL during the call: for an entry point called once per
    control step whose machine code is shorter than releasing and retaking the GIL
    (docs/performance.md §4).  It changes numba's wrapper only, never the arithmetic.
    ``inline=True`` inlines the function's body into its compiled callers (numba's
    ``inline="always"``): for a small building block called once per row of a table,
    where the call itself costs more than the body.  The same operations, the same bits.
    """
    options = JIT_OPTIONS if nogil else {**JIT_OPTIONS, "nogil": False}
    if inline:
        options = {**options, "inline": "always"}

    def compile_(f: F) -> F:
        compiled: F
        if _CACHE_DIR is None:
            compiled = numba.njit(**{**options, "cache": False})(f)
        else:
            compiled = sealed_njit(f, _CACHE_DIR, options)
        COMPILED.append(compiled)
        if signatures:
            register(compiled, tuple(signatures))
        return compiled

    return compile_ if func is None else compile_(func)


def repair_active_cache() -> CacheReport | None:
    """Remove the damaged files of :func:`active_cache_dir` (None when nothing is cached).

    Every ``.nbi``/``.nbc`` file is verified (:func:`dmpbench.variants.compiled.cache.repair_cache`)
    and those that fail are removed, so their functions are compiled anew when next called.
    Call it before any compiled function of the process runs (``dmpbench compile`` does).
    """
    return None if _CACHE_DIR is None else repair_cache(_CACHE_DIR)
