"""Where the cells of a sweep run: local worker processes or a Dask cluster.

An executor maps a picklable function over the sweep's cells and yields the
results as they finish, in any order.  Cells are computed without touching the
file system (:func:`dmpbench.engine.compute.compute_cell`) and written by the process
that drives the sweep, so a cluster needs no shared disk and the results do
not depend on the executor.

* :class:`LocalExecutor` -- ``jobs`` local worker processes (``-1`` uses all
  cores; never more processes than items or CPUs).  The sweep runs its cells
  in killable worker processes of its own (:mod:`dmpbench.engine.workers`);
  :meth:`LocalExecutor.map_unordered` maps any function with joblib.
* :class:`DaskExecutor` -- a ``dask.distributed`` scheduler given by address
  (``tcp://host:8786``) or an existing ``Client``.  Workers need dmpbench
  installed (``pip install 'dmpbench[dask]'``) and, for ``--plugin`` files, the
  same file path.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Executor(ABC):
    """Runs ``fn`` over items, yielding results as they complete."""

    name: str = ""

    @abstractmethod
    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """Yield ``fn(item)`` for every item, in completion order."""

    def describe(self) -> dict[str, Any]:
        """What to record in ``meta.json``."""
        return {"executor": self.name}

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release resources the executor opened."""


class LocalExecutor(Executor):
    """Local worker processes via joblib (in-process for ``jobs == 1``).

    Parameters
    ----------
    jobs : int
        Number of processes; ``-1`` for all cores.
    """

    name = "local"

    def __init__(self, jobs: int = 1) -> None:
        if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs == 0 or jobs < -1:
            raise ValueError(f"jobs must be a positive integer or -1, got {jobs!r}")
        self.jobs = jobs

    def workers_for(self, n_items: int) -> int:
        """Worker processes used for ``n_items``: never more than the items or the CPUs."""
        cpus = os.cpu_count() or 1
        wanted = cpus if self.jobs == -1 else self.jobs
        return max(1, min(wanted, cpus, n_items))

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        workers = self.workers_for(len(items))
        if workers == 1:
            return (fn(item) for item in items)
        from joblib import Parallel, delayed

        return iter(
            Parallel(n_jobs=workers, return_as="generator_unordered")(
                delayed(fn)(item) for item in items
            )
        )

    def describe(self) -> dict[str, Any]:
        return {"executor": self.name, "jobs": self.jobs}


class DaskExecutor(Executor):
    """Cells on a ``dask.distributed`` cluster.

    Parameters
    ----------
    scheduler : str, optional
        Scheduler address, e.g. ``"tcp://10.0.0.5:8786"``.
    client : dask.distributed.Client, optional
        An existing client (takes precedence; not closed by :meth:`close`).
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, client: Any = None) -> None:
        if client is None and not scheduler:
            raise ValueError("the dask executor needs a scheduler address (--scheduler ADDRESS)")
        try:
            from dask.distributed import Client
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError(
                "the dask executor needs dask.distributed (pip install 'dmpbench[dask]')"
            ) from exc
        self._own = client is None
        self.client = client if client is not None else Client(scheduler)
        self.scheduler = scheduler or str(self.client.scheduler.address)

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        from dask.distributed import as_completed

        futures = self.client.map(fn, list(items), pure=False)
        for fut in as_completed(futures):
            yield fut.result()

    def describe(self) -> dict[str, Any]:
        return {"executor": self.name, "scheduler": self.scheduler}

    def close(self) -> None:
        if self._own:
            self.client.close()


def make_executor(kind: str = "local", jobs: int = 1, scheduler: str | None = None) -> Executor:
    """Build an executor by name (``"local"`` or ``"dask"``)."""
    if kind == "local":
        return LocalExecutor(jobs)
    if kind == "dask":
        return DaskExecutor(scheduler)
    raise ValueError(f"unknown executor '{kind}' (use 'local' or 'dask')")
