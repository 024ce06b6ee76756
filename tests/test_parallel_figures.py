"""Figures drawn in forked worker processes: the same results, in order, errors raised here."""

from __future__ import annotations

import functools
import os

import pytest
from dmpbench.reports.figures.parallel import default_jobs, draw_all


def _square(k: int) -> tuple[int, int]:
    return k * k, os.getpid()


def _fails() -> None:
    raise RuntimeError("this figure cannot be drawn")


WORKERS_SCRIPT = """
import functools, os
from dmpbench.reports.figures.parallel import draw_all

def square(k):
    return k * k, os.getpid()

results, other = draw_all([functools.partial(square, k) for k in range(7)], jobs=2,
                          meanwhile=lambda: "tables")
print([r for r, _ in results], other, os.getpid() not in {p for _, p in results})
"""


def test_results_come_back_in_task_order_from_the_workers() -> None:
    """In a fresh single-threaded process (the test process may run other threads)."""
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", WORKERS_SCRIPT], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[0] == "[0, 1, 4, 9, 16, 25, 36] tables True"


def test_one_job_draws_here_in_order() -> None:
    tasks = [functools.partial(_square, k) for k in range(3)]
    results, other = draw_all(tasks, jobs=1)
    assert results == [(0, os.getpid()), (1, os.getpid()), (4, os.getpid())]
    assert other is None


def test_an_error_in_a_worker_is_raised_here() -> None:
    with pytest.raises(RuntimeError, match="cannot be drawn"):
        draw_all([functools.partial(_square, 1), _fails], jobs=2)


def test_bad_job_count_is_refused() -> None:
    assert 1 <= default_jobs() <= 2
    with pytest.raises(ValueError, match="jobs >= 1"):
        draw_all([], jobs=0)


def test_a_process_running_other_threads_draws_here_instead_of_forking() -> None:
    import threading

    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        tasks = [functools.partial(_square, k) for k in range(4)]
        results, _ = draw_all(tasks, jobs=2)
    finally:
        stop.set()
        other.join()
    assert [r for r, _ in results] == [0, 1, 4, 9]
    assert {pid for _, pid in results} == {os.getpid()}  # no fork beside a running thread
