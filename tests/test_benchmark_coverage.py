"""Every built-in variant has a ``fit`` and a ``step`` (or control-cycle) benchmark.

``make bench`` and the instruction gate must measure every variant's ``fit`` and ``step``;
this keeps a new built-in variant from landing without them.  Benchmarks are
found by name in ``tests/benchmarks`` without running them.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from dmpbench import variants

BENCH_DIR = Path(__file__).with_name("benchmarks")


def _benchmark_names() -> set[str]:
    names: set[str] = set()
    for path in BENCH_DIR.glob("test_bench_*.py"):
        tree = ast.parse(path.read_text())
        names |= {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    return names


#: The peer libraries' adapters (dmpbench.variants.peers, the ``peers`` extra) are not ours to
#: gate: their speed is the library's, reported per cell as ``us_per_step``.
PEERS_PACKAGE = "dmpbench.variants.peers."
BUILTIN = sorted(
    n
    for n in variants.available()
    if variants.get(n).__module__.startswith("dmpbench.variants.")
    and not variants.get(n).__module__.startswith(PEERS_PACKAGE)
)


def test_the_builtins_are_found() -> None:
    assert {"dmp", "dmp_pp", "dmp_rot", "dmp_bio_plus", "vmp"} <= set(BUILTIN)


@pytest.mark.parametrize("name", BUILTIN)
def test_variant_has_fit_and_step_benchmarks(name: str) -> None:
    names = _benchmark_names()
    assert f"test_bench_{name}_fit" in names, f"no fit benchmark for {name!r}"
    assert {f"test_bench_{name}_step", f"test_bench_{name}_cycle"} & names, (
        f"no step/cycle benchmark for {name!r}"
    )
