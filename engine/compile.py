"""Load or compile the machine code of the compiled core (``dmpbench compile``).

The per-step work is compiled (variants/compiled/jit.py) the first time it runs on a
machine and cached on disk (a directory named by the compiled sources' hash); every later
process loads it from there.  :func:`compile_variants` loads every entry point of the
registry (:data:`dmpbench.variants.compiled.entry_points.ENTRY_POINTS`, each with the
signatures it is called with), so that this happens once, at installation (``make
install``), and not inside the first sweep or test (docs/performance.md §2).  The modules
are shared out among worker processes (one per core, at most two by default), which write
into the one cache under its lock; a module whose entry points call another module's
entry points starts once that module is compiled, so no function is compiled twice at
the same time.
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
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from typing import Any

from ..variants import compiled
from ..variants.compiled.entry_points import ENTRY_POINTS, warm
from ..variants.compiled.jit import COMPILED

#: Worker processes of :func:`compile_variants` by default: the cores, at most this many.
DEFAULT_JOBS = 2


def _reached(function: Any) -> set[Any]:
    """The compiled functions ``function`` calls, directly or through others (by name)."""
    compiled_functions = {id(f): f for f in COMPILED}
    seen: dict[int, Any] = {}
    todo = [function]
    while todo:
        f = todo.pop()
        py = getattr(f, "py_func", f)
        for name in py.__code__.co_names:
            g = py.__globals__.get(name)
            if id(g) in compiled_functions and id(g) not in seen:
                seen[id(g)] = g
                todo.append(g)
    return set(seen.values())


def _plan() -> tuple[list[str], dict[str, set[str]]]:
    """The modules holding entry points, largest first, and the modules each one needs.

    A module's size is the number of compiled functions its entry points reach; it needs
    the modules whose entry points those include (their machine code is linked into its
    own).
    """
    entries: dict[str, list[Any]] = {}
    for entry in ENTRY_POINTS:
        entries.setdefault(entry.module, []).append(entry.function)
    owner = {id(f): m for m, functions in entries.items() for f in functions}
    reached = {m: set().union(*(_reached(f) for f in fs)) for m, fs in entries.items()}
    needs = {m: {owner[id(f)] for f in reached[m] if id(f) in owner} - {m} for m in entries}
    return sorted(entries, key=lambda m: -len(reached[m])), needs


def _modules() -> list[str]:
    """The modules holding entry points in an order that compiles each after those it needs
    (the largest ready one first; in a cycle of needs, the largest module not yet taken)."""
    order: list[str] = []
    done: set[str] = set()
    modules, needs = _plan()
    while len(order) < len(modules):
        ready = [m for m in modules if m not in done and needs[m] <= done]
        m = ready[0] if ready else next(m for m in modules if m not in done)
        order.append(m)
        done.add(m)
    return order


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
    # fork only a single-threaded process (a fork while other threads run can deadlock)
    forkable = "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
    if jobs == 1 or not forkable:
        return [_load(m) for m in _modules()]
    modules, needs = _plan()
    workers = min(jobs, len(modules))
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as executor:
        return _share_out(executor, modules, needs, workers)


def _share_out(
    executor: Executor, modules: list[str], needs: dict[str, set[str]], jobs: int
) -> list[tuple[str, float]]:
    """Run :func:`_load` of every module, at most ``jobs`` at a time, each once the modules
    it needs are done.

    A module started while one it needs is still compiling in another process would
    compile that module's functions a second time, at the same time.  The largest ready
    module goes first; when none is ready and none is running (a cycle of needs), the
    largest waiting one.  A worker's error is raised here, as is the executor's
    ``BrokenProcessPool`` when a worker process dies.
    """
    waiting = list(modules)
    done: set[str] = set()
    results: list[tuple[str, float]] = []
    running: dict[Future[tuple[str, float]], str] = {}
    while waiting or running:
        while waiting and len(running) < jobs:
            ready = [m for m in waiting if needs[m] <= done]
            if not ready and running:
                break  # wait for a module it needs
            m = (ready or waiting)[0]
            waiting.remove(m)
            running[executor.submit(_load, m)] = m
        finished, _ = wait(running, return_when=FIRST_COMPLETED)
        for future in finished:
            results.append(future.result())  # raises the worker's error
            done.add(running.pop(future))
    return results
