"""``dmpbench compile`` shares the compiled core's modules out among worker processes."""

from __future__ import annotations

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


class _Pool:
    """A pool that runs each task when it is given, recording the order (or failing one)."""

    def __init__(self, fail: str = "") -> None:
        self.started: list[str] = []
        self.fail = fail

    def apply_async(self, f, args, callback, error_callback):  # type: ignore[no-untyped-def]
        (module,) = args
        self.started.append(module)
        if module == self.fail:
            error_callback(RuntimeError(f"compiling {module} failed"))
        else:
            callback((module, 0.0))


def test_the_modules_are_shared_out_after_their_needs_and_failures_raise() -> None:
    needs = {"a": {"c"}, "b": set(), "c": set(), "d": {"a", "b"}}
    pool = _Pool()
    done = compile_mod._share_out(pool, ["d", "a", "b", "c"], needs, jobs=2)
    assert pool.started == ["b", "c", "a", "d"]  # the first ready in size order, each time
    assert sorted(m for m, _ in done) == ["a", "b", "c", "d"]
    with pytest.raises(RuntimeError, match="compiling c failed"):
        compile_mod._share_out(_Pool(fail="c"), ["d", "a", "b", "c"], needs, jobs=2)
