"""The sweep: a grid of (scenario, variant) cells run by an executor into a run directory.

:func:`run_sweep` computes every cell with :func:`compute_cell` (no file
access, so any :class:`~dmpbench.engine.executors.Executor` can run it),
stores each finished cell as it arrives (:mod:`dmpbench.engine.store`) and
finally writes ``results.csv`` and ``meta.json``.  With ``resume=True`` it keeps
the finished cells whose fingerprint (scenario definition, variant, parameters,
metric list, dmpbench version, code state) still matches and recomputes cells
whose own definition changed; a finished cell computed with another metric
list, dmpbench version or code (:func:`dmpbench.engine.provenance.code_state`)
makes it refuse with a ``ValueError`` naming the difference, so one run
directory never mixes code states.

Every sweep appends an entry to the directory's run history
(:mod:`dmpbench.engine.history`) at its start and closes it at its end, so
a killed sweep stays on record.  Local cells run in worker processes that the
sweep kills at a cell's time limit when the cell ignores its in-process
watchdog (:mod:`dmpbench.engine.workers`); on other executors (Dask) the
limit is not enforced, and the sweep says so when it starts.  The cell itself
is computed by :mod:`dmpbench.engine.compute` (re-exported here); which
finished cells a resume keeps is :mod:`dmpbench.engine.resume`.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Iterator, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

from .. import variants
from ..scenarios.scenario import Scenario
from ..scenarios.scenario import get as get_scenario
from . import history, provenance
from . import ownership as rundir
from . import store as st
from .compute import (
    FAILED_STATUSES,
    CellOutput,
    CellSpec,
    Evaluator,
    compute_cell,
    default_cell_timeout,
    encode_output,
    now,
)
from .executors import Executor, LocalExecutor
from .resume import load_finished_record
from .workers import run_cells

__all__ = [
    "FAILED_STATUSES",
    "CellOutput",
    "CellSpec",
    "Evaluator",
    "compute_cell",
    "default_cell_timeout",
    "describe_variant",
    "run_sweep",
]


# --------------------------------------------------------------------------- #
# the sweep
# --------------------------------------------------------------------------- #
def _resolve_scenarios(scenarios: Iterable[str | Scenario]) -> list[Scenario]:
    out: dict[str, Scenario] = {}
    for sc in scenarios:
        obj = get_scenario(sc) if isinstance(sc, str) else sc
        if not isinstance(obj, Scenario):
            raise TypeError(f"expected a scenario name or Scenario, got {type(sc).__name__}")
        out.setdefault(obj.name, obj)
    if not out:
        raise ValueError("no scenarios to run")
    return list(out.values())


def _resolve_metric_names(
    names: Sequence[str] | None, evaluate: Evaluator | None
) -> tuple[str, ...] | None:
    if names is None:
        return None
    if evaluate is None:
        raise ValueError("metric_names given without an evaluate function")
    if isinstance(names, str) or not all(isinstance(n, str) and n for n in names):
        raise ValueError(f"metric_names must be a sequence of non-empty names, got {names!r}")
    return tuple(names)


def _resolve_variants(names: Iterable[str]) -> list[str]:
    out = list(dict.fromkeys(names))
    if not out:
        raise ValueError("no variants to run")
    for name in out:
        variants.get(name)  # ValueError listing the available ones
    return out


def describe_variant(name: str, specs: Sequence[CellSpec]) -> dict[str, Any]:
    """``meta.json``'s entry of variant ``name``: label and capabilities as its cells ran it.

    Read from the variant configured with each distinct set of constructor keywords
    its cells use (:func:`dmpbench.variants.configured`: the scenario's settings and
    the sweep's extra parameters, as :func:`~dmpbench.engine.cell.run_cell` builds it).
    ``label`` is the first configuration's, ``capabilities`` the union of all; when the
    configurations differ in either, ``configurations`` lists each one (its ``params``,
    ``label`` and ``capabilities``) in grid order (docs/run-directory.md §1.5).
    """
    seen: list[tuple[dict[str, Any], str, list[str]]] = []
    for spec in specs:
        if spec.variant != name:
            continue
        params = {**spec.scenario.params_for(name), **spec.extra_params}
        if any(params == p for p, _, _ in seen):
            continue
        shown = variants.configured(name, **params)
        seen.append((params, str(shown.label), sorted(shown.capabilities)))
    if not seen:  # no cell of it: the default configuration
        shown = variants.configured(name)
        seen.append(({}, str(shown.label), sorted(shown.capabilities)))
    entry: dict[str, Any] = {
        "label": seen[0][1],
        "capabilities": sorted({c for _, _, caps in seen for c in caps}),
    }
    if len({(label, tuple(caps)) for _, label, caps in seen}) > 1:
        entry["configurations"] = [
            {"params": p, "label": label, "capabilities": caps} for p, label, caps in seen
        ]
    return entry


def run_sweep(
    scenarios: Iterable[str | Scenario],
    variant_names: Iterable[str],
    out_dir: str | Path,
    jobs: int = 1,
    resume: bool = False,
    evaluate: Evaluator | None = None,
    extra_params: Mapping[str, Mapping[str, Any]] | None = None,
    progress: bool = True,
    executor: Executor | None = None,
    metric_names: Sequence[str] | None = None,
    overwrite: bool = True,
    cell_timeout: float | None = None,
    command: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Run every (scenario, variant) cell and write the run directory.

    Parameters
    ----------
    scenarios : iterable of str or Scenario
        Scenario names (or objects), in report order.
    variant_names : iterable of str
        Registered variant names.
    out_dir : path
        Run directory (created; its format is ``docs/run-directory.md``).
    jobs : int
        Worker processes (``-1`` = all cores; never more than cells or CPUs).
        Results do not depend on it.  Even ``1`` computes the cells in a
        (forked) worker process, so that a cell over its limit can be killed.
    resume : bool
        Keep finished cells of a previous (interrupted) sweep in ``out_dir``
        and compute only the others (and those whose definition changed).
        Without it, earlier cell files in ``out_dir`` are discarded.
    evaluate : callable, optional
        ``evaluate(cell) -> [(metric, value, note), ...]`` (the CLI passes
        :func:`dmpbench.metrics.registry.evaluate`); no metric rows when omitted.
    extra_params : mapping, optional
        Per-variant constructor keywords applied to every scenario.
    progress : bool
        Show a tqdm progress bar on stderr.
    executor : Executor, optional
        Where the cells run (default: :class:`~dmpbench.engine.executors.LocalExecutor`
        with ``jobs`` processes; e.g. a :class:`~dmpbench.engine.executors.DaskExecutor`).
        Cells are computed on the workers and written here, so the results
        are the same whichever executor runs them.
    metric_names : sequence of str, optional
        The metrics ``evaluate`` computes, in order.  Stored with every cell
        (with the dmpbench version and code state) so that ``resume`` refuses
        a directory computed with another metric list.
    overwrite : bool
        Without ``resume``, replace the files of an earlier run in ``out_dir``
        (the command line passes ``--overwrite``; default True).  Whatever it
        is, dmpbench writes only into a new or empty directory or a
        directory holding its marker file, deletes only files it writes, and
        holds an exclusive lock on the directory while the sweep runs.  The
        run history in ``meta.json`` is kept either way.
    cell_timeout : float, optional
        Time limit of every cell [s]; default :func:`default_cell_timeout` of
        the cell's scenario.  A cell over it is stopped and recorded with
        status ``timed_out``; the sweep goes on.  With the local executor a
        cell that ignores the ``SIGALRM`` watchdog has its worker process
        killed shortly after (:data:`dmpbench.engine.workers.GRACE`); other
        executors do not enforce it (a warning on stderr says so).
    command : sequence of str, optional
        The command recorded in the run history (``argv``; default ``sys.argv``).

    Returns
    -------
    list of dict
        The per-cell records, in grid order.

    Raises
    ------
    ValueError
        For unknown names, bad ``jobs``, ``metric_names`` without ``evaluate``,
        or (``resume``) finished cells computed with another metric list,
        dmpbench version or code state;
        :class:`~dmpbench.engine.ownership.RunDirError` (a ``ValueError``) for
        a directory that is not a run directory, a run directory without
        ``resume``/``overwrite``, or one another process is writing.
    """
    if executor is None:
        executor = LocalExecutor(jobs)
    scs = _resolve_scenarios(scenarios)
    names = _resolve_variants(variant_names)
    extra = {k: dict(v) for k, v in (extra_params or {}).items()}
    metrics = _resolve_metric_names(metric_names, evaluate)
    if cell_timeout is not None and not cell_timeout > 0:
        raise ValueError(f"cell_timeout must be > 0 seconds, got {cell_timeout!r}")
    version = provenance.package_version()
    code = provenance.code_state()
    out = Path(out_dir)
    rundir.check_run_dir(out, resume=resume, overwrite=overwrite)  # before creating anything
    out.mkdir(parents=True, exist_ok=True)
    with rundir.RunLock(out) as lock:
        rundir.check_run_dir(out, resume=resume, overwrite=overwrite)  # again, owning it
        specs = [
            CellSpec(
                sc,
                v,
                extra.get(v, {}),
                metrics,
                version,
                code.id,
                default_cell_timeout(sc) if cell_timeout is None else cell_timeout,
            )
            for sc in scs
            for v in names
        ]
        sweep = _Sweep(out, specs, scs, names, code, resume, executor, lock.fileno())
        sweep.command = list(sys.argv if command is None else command)
        return sweep.run(evaluate, progress)


class _Sweep:
    """One sweep holding the directory's lock: its history entry, cells and ``meta.json``."""

    def __init__(
        self,
        out: Path,
        specs: list[CellSpec],
        scs: list[Scenario],
        names: list[str],
        code: provenance.CodeState,
        resume: bool,
        executor: Executor,
        lock_fd: int | None,
    ) -> None:
        self.out, self.specs, self.scs, self.names = out, specs, scs, names
        self.code, self.resume, self.executor, self.lock_fd = code, resume, executor, lock_fd
        self.records: dict[str, dict[str, Any]] = {}
        self.invalid: dict[str, str] = {}
        self.computed: list[dict[str, Any]] = []
        self.command: list[str] = list(sys.argv)

    def _meta(self, runs: list[dict[str, Any]], records: Sequence[Mapping[str, Any]]) -> None:
        st.write_meta(
            self.out,
            code=provenance.code_version(self.code),
            packages=provenance.package_versions(),
            machine=provenance.machine_info(),
            runs=runs,
            scenarios=self.scs,
            variants={v: describe_variant(v, self.specs) for v in self.names},
            records=records,
            started=history.first_start(runs),
        )

    def _open_history(self, started: str) -> tuple[list[dict[str, Any]], dict[str, Any] | None]:
        """The directory's history with stale entries closed, and its ``meta.json`` (if read)."""
        path = self.out / st.META_FILE
        meta = st.read_json(path) if path.is_file() else None
        runs, problem = history.read_history(meta)
        if path.is_file() and meta is None:
            problem = "it is not readable JSON"
        if problem:
            print(
                f"dmpbench: warning: {path}: {problem}; its run history is kept only in part",
                file=sys.stderr,
            )
        history.close_stale(runs, self.out, started)
        return runs, meta

    def run(self, evaluate: Evaluator | None, progress: bool) -> list[dict[str, Any]]:
        """Compute the cells that are not finished and write the directory."""
        started = now()
        out = self.out
        runs, meta = self._open_history(started)
        had_run = meta is not None or rundir.is_run_dir(out)
        mode = "resume" if self.resume else ("overwrite" if had_run else "fresh")
        if self.resume:
            rundir.remove_torn_writes(out)
        else:
            rundir.clear_outputs(out)
            meta = None
        if self.resume:
            stored = st.read_json(out / st.CODE_FILE)
            old_code = provenance.CodeState.from_dict(stored) if stored else None
            for spec in self.specs:
                rec = load_finished_record(out, spec, old_code, self.code, self.invalid)
                if rec is not None:
                    self.records[spec.key] = rec
        for key, problem in self.invalid.items():
            print(f"dmpbench: cell {key} is invalid ({problem}): recomputing it", file=sys.stderr)
        rundir.write_marker(out)
        st.write_json(out / st.CODE_FILE, self.code.to_dict())
        entry = history.new_entry(
            mode=mode,
            started=started,
            executor=self.executor.describe(),
            version=self.specs[0].version,
            code=provenance.code_version(self.code),
            n_cells=len(self.specs),
        )
        entry["argv"] = self.command
        entry["cells"].update(reused=len(self.records), invalid=len(self.invalid))
        if self.invalid:
            entry["invalid_cells"] = dict(self.invalid)
        runs.append(entry)
        self._write_running(runs, meta)
        try:
            self._compute(entry["id"], evaluate, progress)
        except BaseException as exc:
            status = history.FAILED if isinstance(exc, Exception) else history.INTERRUPTED
            self._finish(entry, status, f"{type(exc).__name__}: {exc}")
            try:
                self._write_running(runs, meta)
            except OSError:
                pass  # e.g. the full disk that stopped the sweep: the entry stays "running"
            raise
        ordered = [self.records[s.key] for s in self.specs]
        st.assemble_results(out, [s.key for s in self.specs])
        self._finish(entry, history.FINISHED)
        self._meta(runs, ordered)
        return ordered

    def _write_running(self, runs: list[dict[str, Any]], meta: dict[str, Any] | None) -> None:
        """``meta.json`` while the sweep runs: the history with its entry, the rest as it was
        (the cells of the earlier run, which ``results.csv`` still holds), or no cells yet."""
        if meta is None:
            self._meta(runs, [])
        else:
            st.write_json(self.out / st.META_FILE, {**meta, "runs": runs})

    def _finish(self, entry: dict[str, Any], status: str, error: str = "") -> None:
        history.finish_entry(
            entry,
            status=status,
            finished=now(),
            computed=self.computed,
            reused=len(self.records) - len(self.computed),
            invalid=self.invalid,
            error=error,
        )

    def _compute(self, run_id: str, evaluate: Evaluator | None, progress: bool) -> None:
        from tqdm import tqdm

        class _Bar(tqdm):  # type: ignore[misc, type-arg]
            monitor_interval = 0  # no monitor thread: the workers are forked

        todo = [s for s in self.specs if s.key not in self.records]
        # every file the cells may write, listed (one fsync) before any is: --overwrite's list
        listed = [st.cell_files(self.out, s.scenario.name, s.variant) for s in todo]
        rundir.record_files(self.out, [f for files in listed for f in files])
        results = self._results(todo, evaluate, run_id)
        bar = _Bar(
            total=len(self.specs),
            initial=len(self.records),
            desc="dmpbench cells",
            unit="cell",
            file=sys.stderr,
            disable=not progress,
        )
        try:
            for result in results:
                # encoded by the worker that computed it, or here (Dask, killed or dead workers)
                files = result.files if result.files is not None else encode_output(result, run_id)
                st.store_cell(self.out, files)
                key = st.cell_key(files.scenario, files.variant)
                # read back as --resume and check_run will: a cell that does not validate
                # stops the sweep here, not at the next resume
                stored, problem = st.read_cell(self.out, key)
                if stored is None:
                    why = problem or "its .json or .csv is missing"
                    raise RuntimeError(f"cell {key} did not read back after writing: {why}")
                self.records[key] = stored
                self.computed.append(stored)
                bar.set_postfix_str(key, refresh=False)
                bar.update(1)
        finally:
            bar.close()
            close = getattr(results, "close", None)
            if close is not None:
                close()  # stop the workers now, not when the generator is collected

    def _results(
        self, todo: list[CellSpec], evaluate: Evaluator | None, run_id: str
    ) -> Iterator[CellOutput]:
        ex = self.executor
        if not isinstance(ex, LocalExecutor):
            limits = sorted({s.timeout for s in todo if s.timeout is not None})
            if limits:
                print(
                    f"dmpbench: warning: the cell time limit ({limits[0]:g} s"
                    f"{' or more' if len(limits) > 1 else ''}, --cell-timeout) is not enforced "
                    f"on the {ex.name or type(ex).__name__} executor: cells run in worker "
                    "threads, where the SIGALRM watchdog cannot stop them, so a cell that "
                    "never returns holds its worker",
                    file=sys.stderr,
                )
            return ex.map_unordered(partial(compute_cell, evaluate=evaluate), todo)
        workers = ex.workers_for(len(todo))
        if ex.jobs > 1 and workers < ex.jobs:
            print(
                f"dmpbench: --jobs {ex.jobs} capped to {workers} worker process(es) "
                f"({len(todo)} cells to compute, {os.cpu_count() or 1} CPUs)",
                file=sys.stderr,
            )
        if not todo:
            return iter(())
        close = () if self.lock_fd is None else (self.lock_fd,)
        encode = partial(encode_output, run=run_id)
        return run_cells(todo, evaluate, workers, close_in_workers=close, encode=encode)
