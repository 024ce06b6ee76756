"""Local calibration for the timing gate.

Before and after every benchmark, the fixed calibration workload
(:func:`test_bench_calibration.calibration_workload`) is timed a few times and
the median of those times is stored as ``extra_info["calibration"]`` in the
pytest-benchmark JSON.  ``tests/benchmarks/gate.py`` divides each benchmark's
median by this *local* calibration when both runs have it, so that load that
comes and goes during a run (other processes on a shared CI machine) affects
the benchmark and its calibration alike.  It is a median, like the benchmark's
own statistic, so that steady load inflates both alike (a fastest time would
dodge the load the benchmark's median sees, and the ratio would grow with it).
Without it, the gate falls back to the calibration benchmark of the run.

It also keeps the whole-command benchmarks (marker ``commands``,
``test_bench_commands.py``) out of every run that does not ask for them with ``-m``.
"""

from __future__ import annotations

import importlib.util
import statistics
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "_dmpbench_calibration", Path(__file__).with_name("test_bench_calibration.py")
)
assert _spec is not None and _spec.loader is not None
_calibration = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_calibration)

#: Timed repetitions of the calibration workload before and after each benchmark.
REPEATS = 5


def _calibrate() -> list[float]:
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        _calibration.calibration_workload()
        times.append(time.perf_counter() - t0)
    return times


@pytest.fixture(autouse=True)
def _local_calibration(request: pytest.FixtureRequest) -> Iterator[None]:
    if "benchmark" not in request.fixturenames:
        yield
        return
    bench = request.getfixturevalue("benchmark")  # skips here under --benchmark-skip
    before = _calibrate()
    yield
    bench.extra_info["calibration"] = statistics.median(before + _calibrate())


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
