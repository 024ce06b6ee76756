"""Load or compile the machine code of the compiled core (``dmpbench compile``).

The per-step work is compiled (variants/compiled/jit.py) the first time it runs on a
machine and cached on disk (a directory named by the compiled sources' hash); every later
process loads it from there.  :func:`compile_variants` loads every entry point of the
registry (:data:`dmpbench.variants.compiled.entry_points.ENTRY_POINTS`, each with the
signatures it is called with), so that this happens once, at installation (``make
install``), and not inside the first sweep or test (docs/performance.md §2).  The modules
are shared out among worker processes (one per core, at most two by default), which write
into the one cache under its lock.
``dmpbench compile`` first removes the cache's damaged files
(:func:`dmpbench.variants.compiled.jit.repair_active_cache`, before any compiled code is
loaded), so that it always leaves a cache that verifies.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import pkgutil
import sys
import threading
import time

from ..variants import compiled
from ..variants.compiled.entry_points import ENTRY_POINTS, warm

#: Worker processes of :func:`compile_variants` by default: the cores, at most this many.
DEFAULT_JOBS = 2


def _modules() -> list[str]:
    """The modules holding entry points, those with the most signatures first (compiled
    first, so that the small ones fill in at the end)."""
    counts: dict[str, int] = {}
    for entry in ENTRY_POINTS:
        counts[entry.module] = counts.get(entry.module, 0) + len(entry.signatures)
    return sorted(counts, key=lambda m: -counts[m])


def _load(module: str) -> tuple[str, float]:
    """Load (or compile) the entry points of ``module``: what, and the seconds it took."""
    t0 = time.perf_counter()
    count = warm(sys.modules[module])
    return f"{module.rsplit('.', 1)[-1]} ({count} signatures)", time.perf_counter() - t0


def compile_variants(jobs: int | None = None) -> list[tuple[str, float]]:
    """Load (or compile) every entry point of the registry, module by module.

    Parameters
    ----------
    jobs : int, optional
        Processes sharing the modules out (default: the cores, at most
        :data:`DEFAULT_JOBS`).  1, or a platform without ``fork``, loads them in
        this process; otherwise forked workers compile them into the on-disk cache
        and this process loads nothing.

    Returns
    -------
    list of (str, float)
        What was loaded (a module and its number of signatures) and the seconds it
        took, in order of completion.

    Raises
    ------
    ValueError
        If ``jobs`` is below 1.
    """
    if jobs is None:
        jobs = min(DEFAULT_JOBS, os.cpu_count() or 1)
    if jobs < 1:
        raise ValueError(f"compile_variants needs jobs >= 1, got {jobs}")
    for info in pkgutil.iter_modules(compiled.__path__):  # every module of the compiled core
        importlib.import_module(f"{compiled.__name__}.{info.name}")
    modules = _modules()
    # fork only a single-threaded process (a fork while other threads run can deadlock)
    forkable = "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
    if jobs == 1 or not forkable:
        return [_load(m) for m in modules]
    with multiprocessing.get_context("fork").Pool(min(jobs, len(modules))) as pool:
        return list(pool.imap_unordered(_load, modules))
