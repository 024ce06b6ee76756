"""``dmpbench compile`` shares the compiled core's modules out among worker processes."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import pytest
from dmpbench.engine import compile as compile_mod
from dmpbench.variants.compiled.entry_points import ENTRY_POINTS


def test_every_module_with_entry_points_is_loaded_once() -> None:
    done = compile_mod.compile_variants(jobs=2)  # from the cache `make install` filled
    modules = compile_mod._modules()  # after compile imported every compiled module
    assert sorted(modules) == sorted({e.module for e in ENTRY_POINTS})
    names = sorted(what.split(" ")[0] for what, _ in done)
    assert names == sorted(m.rsplit(".", 1)[-1] for m in modules)


def test_bad_job_count_is_refused() -> None:
    with pytest.raises(ValueError, match="jobs >= 1"):
        compile_mod.compile_variants(jobs=0)


def test_a_module_is_compiled_after_the_modules_whose_entry_points_it_calls() -> None:
    compile_mod.compile_variants(jobs=1)  # imports every compiled module (from the cache)
    _, needs = compile_mod._plan()
    order = compile_mod._modules()
    cycle = "dmpbench.variants.compiled.via_cycle"
    assert {"dmpbench.variants.compiled.via_event", "dmpbench.variants.compiled.dmp_pp_cycle"} <= (
        needs[cycle]
    )
    for m in order:
        assert all(order.index(d) < order.index(m) for d in needs[m]), m


class _Executor:
    """Runs a task when :func:`concurrent.futures.wait` asks for it, recording how many
    were running at once, the order they started in, and failing one module on request."""

    def __init__(self, fail: str = "") -> None:
        self.started: list[str] = []
        self.most = 0
        self.fail = fail
        self.pending: list[tuple[Future, str]] = []

    def submit(self, f, module):  # type: ignore[no-untyped-def]
        self.started.append(module)
        future: Future = Future()
        self.pending.append((future, module))
        self.most = max(self.most, len(self.pending))
        return future

    def finish_first(self) -> None:
        future, module = self.pending.pop(0)
        if module == self.fail:
            future.set_exception(RuntimeError(f"compiling {module} failed"))
        else:
            future.set_result((module, 0.0))


def _waiting_on(executor: _Executor):  # type: ignore[no-untyped-def]
    def wait(futures, return_when):  # type: ignore[no-untyped-def]
        executor.finish_first()
        return {f for f in futures if f.done()}, set()

    return wait


_NEEDS = {"a": {"c"}, "b": set(), "c": set(), "d": {"a", "b"}, "e": set()}


def test_the_modules_are_shared_out_after_their_needs(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    executor = _Executor()
    monkeypatch.setattr(compile_mod, "wait", _waiting_on(executor))
    done = compile_mod._share_out(executor, ["d", "a", "b", "c", "e"], _NEEDS, jobs=2)  # type: ignore[arg-type]
    assert executor.started == ["b", "c", "e", "a", "d"]  # the first ready in size order
    assert executor.most == 2  # never more than jobs at once
    assert sorted(m for m, _ in done) == ["a", "b", "c", "d", "e"]


def test_a_cycle_of_needs_starts_the_largest_waiting_module(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    executor = _Executor()
    monkeypatch.setattr(compile_mod, "wait", _waiting_on(executor))
    needs = {"x": {"y"}, "y": {"x"}}
    done = compile_mod._share_out(executor, ["x", "y"], needs, jobs=2)  # type: ignore[arg-type]
    assert executor.started == ["x", "y"] and len(done) == 2


def test_a_worker_s_error_is_raised(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    executor = _Executor(fail="c")
    monkeypatch.setattr(compile_mod, "wait", _waiting_on(executor))
    with pytest.raises(RuntimeError, match="compiling c failed"):
        compile_mod._share_out(executor, ["d", "a", "b", "c", "e"], _NEEDS, jobs=2)  # type: ignore[arg-type]


def _die(module: str) -> tuple[str, float]:
    os._exit(1)


def test_a_worker_process_that_dies_raises_instead_of_hanging(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(compile_mod, "_load", _die)
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=2, mp_context=context) as executor:
        with pytest.raises(BrokenProcessPool):
            compile_mod._share_out(executor, ["a", "b"], {"a": set(), "b": set()}, jobs=2)
