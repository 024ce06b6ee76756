"""Draw a report's figures in forked worker processes, one figure at a time.

A figure is independent of every other: it reads the run and writes its own PNG.
Nearly all of a report's time is matplotlib laying out and rasterising them, so
:func:`draw_all` shares the figures out among worker processes (one per core, at
most :data:`DEFAULT_JOBS`), forked from the process building the report: they hold
the same open run and the same matplotlib state, and draw exactly what that
process would, byte for byte.  Where ``fork`` is not available, or with one job,
the figures are drawn here, in order.  docs/performance.md §5.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

#: Worker processes by default: the cores, at most this many.
DEFAULT_JOBS = 2

#: The figures of the running :func:`draw_all` (inherited by its forked workers).
_TASKS: Sequence[Callable[[], Any]] = ()


def _draw(index: int) -> Any:
    return _TASKS[index]()


def default_jobs() -> int:
    """The worker processes :func:`draw_all` uses by default."""
    return min(DEFAULT_JOBS, os.cpu_count() or 1)


@contextmanager
def _tasks(tasks: Sequence[Callable[[], Any]]) -> Iterator[None]:
    global _TASKS
    _TASKS = tasks
    try:
        yield
    finally:
        _TASKS = ()


def draw_all(
    tasks: Sequence[Callable[[], Any]],
    jobs: int | None = None,
    meanwhile: Callable[[], Any] | None = None,
) -> tuple[list[Any], Any]:
    """Run every drawing task (a figure function with its arguments bound); keep their order.

    Parameters
    ----------
    tasks : sequence of callable
        ``task() -> result`` (a picklable result, e.g. a
        :class:`~dmpbench.reports.figures.style.FigureResult`).
    jobs : int, optional
        Worker processes (default :func:`default_jobs`); 1 draws here.
    meanwhile : callable, optional
        Work for this process while the workers draw (e.g. the tables).

    Returns
    -------
    results : list
        The tasks' results, in the order of ``tasks``.
    other : object
        What ``meanwhile`` returned (None without it).

    Raises
    ------
    ValueError
        If ``jobs`` is below 1.
    Exception
        Whatever a task raised (re-raised here).
    """
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise ValueError(f"drawing figures needs jobs >= 1, got {jobs}")
    # fork only a single-threaded process: a fork while other threads run (a dask client's
    # event loop, a thread pool) can leave a lock held forever in the child
    forkable = "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
    if jobs == 1 or len(tasks) < 2 or not forkable:
        other = meanwhile() if meanwhile is not None else None
        return [task() for task in tasks], other
    with _tasks(tasks), multiprocessing.get_context("fork").Pool(min(jobs, len(tasks))) as pool:
        pending = pool.map_async(_draw, range(len(tasks)), chunksize=1)
        other = meanwhile() if meanwhile is not None else None
        return list(pending.get()), other
