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
