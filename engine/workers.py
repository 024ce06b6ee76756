"""Local worker processes that the sweep can kill: a cell that ignores its time limit is stopped.

:func:`run_cells` computes cells (:func:`~dmpbench.engine.compute.compute_cell`)
in ``workers`` child processes and yields each :class:`~dmpbench.engine.compute.CellOutput`
as it finishes.  Inside a worker every cell runs under its ``SIGALRM``
watchdog, as before; the process driving the sweep keeps a second watchdog per
worker: a worker whose cell has not finished executing
:data:`GRACE_FACTOR` × its limit + :data:`GRACE` seconds after it was handed
over (code that blocks or ignores ``SIGALRM``, a C call that never returns) is
killed and replaced, and the cell is recorded ``timed_out`` with its limit.  A
worker that dies otherwise (killed from outside, a crash in a C extension)
records its cell ``failed``.  Either way the other workers go on and every
cell finished so far has been yielded; ``--resume`` retries both kinds.

Every worker leads its own process group, and a worker is always ended with
its whole group (``SIGKILL`` to the group): the processes a cell started
(``subprocess``, ``multiprocessing``, a solver binary), which ignore the
worker's ``SIGALRM`` and may ignore ``SIGTERM`` too, die with it instead of
surviving the sweep re-parented to ``init``.  The group goes when a worker
is killed at a cell's limit, when a cell timed out under the in-worker
watchdog (the worker is replaced: the cell may have left processes behind),
when the sweep ends, and when the driving process dies.  A process that
leaves the group on purpose (``setsid``, ``start_new_session``) is not
followed.

Workers are forked (where the platform has ``fork``) once per sweep, so they
hold every variant, scenario and metric registered in the driving process,
``--plugin`` files included, at no start-up cost; ``--jobs 1`` runs its cells
in one such worker.  The time after a cell executed (evaluating its metrics,
sending it back) is not limited, as before.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from ..plugins import load_plugin_file
from .compute import CellOutput, CellSpec, Evaluator, output_of, run_limited, timed_out_result
from .store import CellFiles

#: ``encode(output) -> files``: a cell's files as bytes, made in the worker that computed it.
Encoder = Callable[[CellOutput], CellFiles]

#: The step times of an encoded output sent to the driver (they are in its files).
_NO_TIMES = np.empty(0)

#: Seconds a worker gets past its cell's limit (plus :data:`GRACE_FACTOR` of it) before it
#: is killed: the in-worker watchdog comes first whenever the cell lets it.
GRACE = 2.0
GRACE_FACTOR = 1.1


def start_method() -> str:
    """``fork`` where available (workers inherit the registries), else ``spawn``."""
    return "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"


def _watch_parent(parent: int) -> None:
    """End the worker and its process group when the driving process is gone (e.g.
    ``kill -9``), even mid-cell."""
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            try:
                os.killpg(os.getpgid(0), signal.SIGKILL)  # the worker leads it: itself included
            finally:
                os._exit(3)


def _lead_group(pid: int) -> None:
    """Make ``pid`` the leader of a new process group (called by the worker and by its
    parent, so the group exists whichever runs first)."""
    try:
        os.setpgid(pid, pid)
    except OSError:  # already done by the other side, or the worker has ended
        pass


def _serve(
    conn: Connection,
    evaluate: Evaluator | None,
    here: bool,
    parent: int,
    close: Sequence[int],
    one_blas_thread: bool,
    encode: Encoder | None = None,
) -> None:
    """A worker's loop: receive ``(index, spec)``, send ``ran``, then ``done`` or ``error``.

    ``here``: evaluate the cell in the worker (``done`` holds the output, with
    its files encoded by ``encode`` when given), else send the executed cell
    for the driving process to evaluate.
    ``one_blas_thread``: limit the maths libraries' thread pools to one thread
    (several workers would otherwise oversubscribe the cores, as joblib's
    workers never did: measured up to 26 % slower cells with ``--jobs 2``).
    """
    _lead_group(0)
    if one_blas_thread:
        threadpool_limits(limits=1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driving process's to handle
    for fd in close:  # e.g. the run directory's lock: it must die with the driving process
        try:
            os.close(fd)
        except OSError:
            pass
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        index, spec = msg
        try:
            for path in spec.plugin_files:
                load_plugin_file(path)
            cell, wall = run_limited(spec)
            conn.send(("ran", index, None))
            if here:
                out = output_of(spec, cell, wall, evaluate)
                if encode is not None:  # the driver stores the bytes: send only those
                    out = CellOutput(out.record, [], None, _NO_TIMES, encode(out))
                conn.send(("done", index, out))
            else:
                conn.send(("cell", index, (cell, wall)))
        except BaseException as exc:  # everything goes back to the driver
            try:
                conn.send(("error", index, (exc, traceback.format_exc())))
            except Exception:  # an exception that does not pickle
                conn.send(("error", index, (RuntimeError(repr(exc)), traceback.format_exc())))


class _Worker:
    """One worker process, its pipe, and the cell it is computing (with its kill deadline)."""

    def __init__(
        self,
        ctx: Any,
        evaluate: Evaluator | None,
        here: bool,
        close: Sequence[int],
        one_blas_thread: bool,
        encode: Encoder | None = None,
    ) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(
            target=_serve,
            args=(child, evaluate, here, os.getpid(), tuple(close), one_blas_thread, encode),
            daemon=True,
        )
        self.proc.start()
        if self.proc.pid is not None:
            _lead_group(self.proc.pid)
        child.close()
        self.task: tuple[int, CellSpec] | None = None
        self.given = 0.0
        self.deadline: float | None = None
        self.stopped = False

    def give(self, index: int, spec: CellSpec) -> None:
        self.task, self.given = (index, spec), time.monotonic()
        limit = spec.timeout
        self.deadline = None if limit is None else self.given + GRACE_FACTOR * limit + GRACE
        self.conn.send((index, spec))

    def stop(self, kill: bool = False) -> None:
        """End the process and its group: ask it to end (``kill`` false) and wait up to 5 s,
        then kill the group (whatever the cells started; the worker too if it is still on)."""
        if self.stopped:
            return
        self.stopped = True
        if not kill:
            try:
                self.conn.send(None)
                wait([self.proc.sentinel], 5.0)  # ended, but not reaped: its pid stays taken
            except OSError:
                pass
        self.kill_group()
        self.proc.join()
        self.conn.close()

    def kill_group(self) -> None:
        """``SIGKILL`` to the worker's process group (the worker and what its cells started)."""
        pid = self.proc.pid
        if pid is not None:
            try:
                os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass  # the group is gone
        if self.proc.is_alive():  # not its group's leader (setpgid failed): the worker alone
            self.proc.kill()


def _killed_output(spec: CellSpec, wall: float, evaluate: Evaluator | None) -> CellOutput:
    note = (
        f"timed out: stopped after the cell time limit of {spec.timeout:g} s (--cell-timeout); "
        "the cell ignored the in-process watchdog (SIGALRM) and its worker process was killed"
    )
    cell = timed_out_result(spec, note)
    cell.info["worker_killed"] = True
    return output_of(spec, cell, wall, evaluate)


def _died_output(
    spec: CellSpec, exitcode: int | None, wall: float, evaluate: Evaluator | None
) -> CellOutput:
    how = f"killed by signal {-exitcode}" if exitcode and exitcode < 0 else f"exit {exitcode}"
    cell = timed_out_result(spec, f"failed: the worker process running the cell died ({how})")
    cell.status = "failed"
    cell.info = {"worker_exitcode": exitcode}
    return output_of(spec, cell, wall, evaluate)


def run_cells(
    specs: Sequence[CellSpec],
    evaluate: Evaluator | None,
    workers: int,
    close_in_workers: Sequence[int] = (),
    evaluate_in_workers: bool | None = None,
    encode: Encoder | None = None,
) -> Iterator[CellOutput]:
    """Compute ``specs`` in ``workers`` killable processes; yield outputs as cells finish.

    Parameters
    ----------
    specs : sequence of CellSpec
        The cells, handed out in order.
    evaluate : callable, optional
        The metric evaluator (runs in the workers).
    workers : int
        Worker processes (at least 1, at most the number of cells).
    close_in_workers : sequence of int
        File descriptors a forked worker closes first (the run directory's lock).
    evaluate_in_workers : bool, optional
        Evaluate the metrics in the workers (default: when there is more than
        one) or here, in the calling process (one worker: as in-process
        evaluation always did, ``evaluate`` runs where it was called, and
        overlaps with the worker executing the next cell).
    encode : callable, optional
        ``encode(output) -> CellFiles``: the workers that evaluate a cell also
        encode its files (:func:`dmpbench.engine.compute.encode_output`), so
        that the calling process only writes them; such an output's ``files``
        is set.

    Yields
    ------
    CellOutput
        In completion order; a cell whose worker was killed at its limit comes
        back ``timed_out``, one whose worker died ``failed``.

    Raises
    ------
    BaseException
        Whatever a worker raised outside a cell (e.g. from ``evaluate``),
        re-raised here after every worker is stopped.
    """
    ctx = multiprocessing.get_context(start_method())
    todo = deque(enumerate(specs))
    n = max(1, min(workers, len(specs)))
    here = n > 1 if evaluate_in_workers is None else evaluate_in_workers

    def start() -> _Worker:
        return _Worker(ctx, evaluate, here, close_in_workers, n > 1, encode)

    pool = [start() for _ in range(n)]

    def hand_out() -> None:
        for i, w in enumerate(pool):
            if w.task is None and todo:
                if w.stopped or not w.proc.is_alive():  # killed, or died between cells
                    w.stop(kill=True)
                    pool[i] = w = start()
                w.give(*todo.popleft())

    try:
        while todo or any(w.task is not None for w in pool):
            hand_out()
            busy = [w for w in pool if w.task is not None]
            deadlines = [w.deadline for w in busy if w.deadline is not None]
            timeout = max(0.0, min(deadlines) - time.monotonic()) if deadlines else None
            wait([*(w.conn for w in busy), *(w.proc.sentinel for w in busy)], timeout)
            finished: list[CellOutput] = []
            try:
                for w in busy:
                    out = _collect(w, evaluate)
                    if out is not None:
                        finished.append(out)
            except BaseException:
                yield from finished  # what finished before a worker's error is not lost
                raise
            hand_out()  # the next cells first: the workers compute while the caller stores these
            yield from finished
    finally:
        for w in pool:
            w.stop(kill=w.task is not None)


def _collect(w: _Worker, evaluate: Evaluator | None) -> CellOutput | None:
    """What worker ``w`` has to give now: a finished cell, a killed or dead one, or None."""
    assert w.task is not None
    index, spec = w.task
    while w.conn.poll():
        try:
            kind, got, payload = w.conn.recv()
        except (EOFError, OSError):
            break
        if got != index:
            continue
        if kind == "ran":
            w.deadline = None  # executed: evaluating its metrics is not limited
        elif kind == "done":
            w.task, w.deadline = None, None
            if payload.record.get("status") == "timed_out":
                w.stop(kill=True)  # with what the cell started; the next cell gets a new worker
            return payload  # type: ignore[no-any-return]
        elif kind == "cell":
            w.task, w.deadline = None, None
            cell, wall = payload
            if cell.status == "timed_out":
                w.stop(kill=True)
            return output_of(spec, cell, wall, evaluate)
        else:
            exc, text = payload
            raise exc from RuntimeError(f"in the worker process:\n{text}")
    if not w.proc.is_alive():
        w.stop(kill=True)
        w.task, w.deadline = None, None
        return _died_output(spec, w.proc.exitcode, time.monotonic() - w.given, evaluate)
    if w.deadline is not None and time.monotonic() >= w.deadline:
        w.stop(kill=True)
        w.task, w.deadline = None, None
        return _killed_output(spec, time.monotonic() - w.given, evaluate)
    return None
