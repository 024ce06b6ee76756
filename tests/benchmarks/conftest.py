"""Benchmark settings shared by the wall-clock (pytest-benchmark) and instruction runs.

The same files run two ways: ``make bench`` times them with pytest-benchmark (wall
clock, the absolute numbers of README and docs/benchmarks.md), and ``dmpbench bench``
counts their timed calls' instructions under callgrind (the CI gate), through the
counting ``benchmark`` fixture of :mod:`dmpbench.bench.pytest_plugin`.

This file keeps the whole-command benchmarks (marker ``commands``,
``test_bench_commands.py``) out of every run that does not ask for them with ``-m``.
"""

from __future__ import annotations

import pytest


def pytest_benchmark_update_json(config, benchmarks, output_json) -> None:
    """Keep the JSON small (the committed baseline): statistics only, no raw round timings."""
    for bench in output_json.get("benchmarks", []):
        bench.get("stats", {}).pop("data", None)


#: The marker of the whole-command benchmarks (test_bench_commands.py: minutes each).
COMMANDS_MARKER = "commands"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Skip the whole-command benchmarks unless ``-m`` names their marker.

    ``make bench-commands`` selects them with ``-m commands``; the other bench
    targets deselect them (``-m "not commands"``).  A plain ``pytest tests/benchmarks
    --benchmark-only`` skips them instead of starting minutes-long sweeps.
    """
    if COMMANDS_MARKER in (config.getoption("markexpr", "") or ""):
        return
    skip = pytest.mark.skip(
        reason="whole-command benchmark (minutes): run with -m commands (make bench-commands)"
    )
    for item in items:
        if item.get_closest_marker(COMMANDS_MARKER) is not None:
            item.add_marker(skip)
