"""pytest plug-in: a ``benchmark`` fixture that counts instructions instead of timing.

Loaded with ``-p dmpbench.bench.pytest_plugin`` and switched on by
``--instructions-out FILE`` (``dmpbench bench`` does both), it replaces
pytest-benchmark's ``benchmark`` fixture with :class:`InstructionBenchmark`, which
takes the same calls (``benchmark(fn, *args, **kwargs)``, ``benchmark.pedantic(...)``,
``benchmark.extra_info``).  Each benchmark calls its target a few times uncounted (the
warm-up: first-call work such as loading JIT-compiled code and lazy imports), then switches
callgrind's instrumentation on, counts a fixed number of calls, dumps the counts under a
label naming the benchmark and switches instrumentation off again, so that imports,
set-up and compilation are never counted.  The labels and call counts go to
``FILE`` (JSON) at the end of the session; :mod:`dmpbench.bench.callgrind` matches them
with callgrind's dump files.

Without valgrind the requests are no-ops: the same run natively fills the JIT compiler's
cache for the counted run (``--instructions-native``), which is how :mod:`dmpbench.bench.runner`
starts.
"""

from __future__ import annotations

import gc
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from .client import Client, client

#: Counted calls of ``benchmark(fn)`` unless ``--instructions-calls`` says otherwise.
DEFAULT_CALLS = 10
#: Uncounted calls before counting ``benchmark(fn)``: enough for CPython's adaptive
#: interpreter to have specialized the target's code (it quickens a code object after a few
#: executions), so that the counted calls do not depend on what ran before in the process.
WARMUP_CALLS = 10
#: The marker that sets one benchmark's counted calls: ``@pytest.mark.instructions(calls=1)``.
MARKER = "instructions"
#: Label of the empty callable counted once per call count (the harness's own cost).
HARNESS = "<harness>"


#: pytest-benchmark's plug-in name (``-p no:benchmark`` blocks it in a counting run).
PYTEST_BENCHMARK = "benchmark"


def pytest_addhooks(pluginmanager: pytest.PytestPluginManager) -> None:
    """With pytest-benchmark blocked, still declare its hooks (conftests may implement them)."""
    if pluginmanager.is_blocked(PYTEST_BENCHMARK):
        plugin = _pytest_benchmark()
        if plugin is not None:
            plugin.pytest_addhooks(pluginmanager)


def _pytest_benchmark() -> Any:
    try:
        from pytest_benchmark import plugin
    except ImportError:
        return None
    return plugin


def pytest_addoption(parser: pytest.Parser, pluginmanager: pytest.PytestPluginManager) -> None:
    if pluginmanager.is_blocked(PYTEST_BENCHMARK):
        # Its options stay valid (a project's addopts may hold --benchmark-skip); a counting
        # run ignores them.
        plugin = _pytest_benchmark()
        if plugin is not None:
            plugin.pytest_addoption(parser)
    group = parser.getgroup("dmpbench instructions", "instruction counts under callgrind")
    group.addoption(
        "--instructions-out",
        metavar="FILE",
        default=None,
        help="count instructions of the benchmarks' timed calls; write the labels here (JSON)",
    )
    group.addoption(
        "--instructions-calls",
        type=int,
        default=DEFAULT_CALLS,
        metavar="N",
        help=f"counted calls per benchmark(fn) (default {DEFAULT_CALLS}; pedantic: iterations)",
    )
    group.addoption(
        "--instructions-native",
        action="store_true",
        help="run outside valgrind (warms caches; counts nothing)",
    )


def benchmark_key(nodeid: str) -> str:
    """``file.py::test[param]`` from a pytest node id (directories dropped)."""
    path, sep, rest = nodeid.partition("::")
    return f"{path.replace(chr(92), '/').rsplit('/', 1)[-1]}{sep}{rest}"


class InstructionBenchmark:
    """The ``benchmark`` fixture of a counting run (pytest-benchmark's call forms).

    Parameters
    ----------
    key : str
        The benchmark's name in the records (``file.py::test``).
    session : CountingSession
        Where the record goes.
    """

    def __init__(
        self,
        key: str,
        session: CountingSession,
        calls: int | None = None,
        warmup: int | None = None,
    ) -> None:
        self.key = key
        self.calls = calls or session.calls
        self.warmup = WARMUP_CALLS if warmup is None else warmup
        self.name = key.partition("::")[2]
        self.extra_info: dict[str, Any] = {}
        self._session = session
        self._used = False

    def __call__(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """Warm up, then count :attr:`calls` calls of ``fn(*args, **kwargs)``."""
        return self._measure(fn, args, kwargs, self.calls, self.warmup)

    def pedantic(
        self,
        target: Callable[..., Any],
        args: tuple[Any, ...] = (),
        kwargs: dict[str, Any] | None = None,
        setup: Callable[[], Any] | None = None,
        rounds: int = 1,
        warmup_rounds: int = 0,
        iterations: int = 1,
    ) -> Any:
        """pytest-benchmark's ``pedantic``: one counted round of ``iterations`` calls.

        Counts are deterministic, so one round says what ``rounds`` would.  The warm-up is
        the larger of ``warmup_rounds`` and this benchmark's warm-up (ten calls, or the
        marker's ``warmup``).  ``setup`` runs once, uncounted, before the warm-up; its
        arguments serve every call.
        """
        if setup is not None:
            made = setup()
            if made is not None:
                args, kwargs = made
        warmup = max(warmup_rounds, self.warmup)
        return self._measure(target, tuple(args), dict(kwargs or {}), max(1, iterations), warmup)

    def _measure(
        self,
        fn: Callable[..., Any],
        args: tuple[Any, ...],
        kwargs: dict[str, Any],
        calls: int,
        warmup: int,
    ) -> Any:
        if self._used:
            raise RuntimeError(f"{self.key}: the benchmark fixture can be used only once")
        self._used = True
        result = None
        for _ in range(warmup):
            result = fn(*args, **kwargs)
        label = self._session.count(self.key, fn, args, kwargs, calls)
        self._session.record(self.key, label, calls, self.extra_info)
        return result


def _count(
    lib: Client | _NoClient,
    label: str,
    fn: Callable[..., Any],
    args: tuple[Any, ...],
    kwargs: dict[str, Any],
    calls: int,
) -> None:
    """Count ``calls`` calls of ``fn`` as one dump named ``label`` (nothing else counted)."""
    gc.collect()  # the same collector state before every count
    lib.start_instrumentation()
    lib.zero_stats()
    _calls(fn, args, kwargs, calls)
    lib.dump_stats_at(label)
    lib.stop_instrumentation()


def _calls(fn: Callable[..., Any], args: tuple[Any, ...], kwargs: dict[str, Any], n: int) -> None:
    """The counted loop (its own function, so that it can be warmed up uncounted)."""
    for _ in range(n):
        fn(*args, **kwargs)


class _NoClient:
    """The client requests of a native run: nothing to request."""

    def running_on_valgrind(self) -> bool:
        return False

    def start_instrumentation(self) -> None:
        pass

    stop_instrumentation = zero_stats = toggle_collect = start_instrumentation

    def dump_stats_at(self, label: str) -> None:
        pass


def _empty() -> None:
    """The harness's calibration target: a call that does nothing."""


class CountingSession:
    """The plug-in object of a counting run: the fixture and the records.

    Parameters
    ----------
    out : pathlib.Path
        Where the records go at the end of the session.
    calls : int
        Counted calls of ``benchmark(fn)``.
    native : bool
        Run outside valgrind (no counts; warms caches).
    """

    def __init__(self, out: Path, calls: int, native: bool) -> None:
        if calls < 1:
            raise pytest.UsageError(f"--instructions-calls must be >= 1, got {calls}")
        self.out = out
        self.calls = calls
        self.native = native
        # natively nothing is counted: no client library (nor a C compiler) needed
        self.client: Client | _NoClient = _NoClient() if native else client()
        if not native and not self.client.running_on_valgrind():
            raise pytest.UsageError(
                "--instructions-out counts under valgrind only: run under "
                "`valgrind --tool=callgrind --instr-atstart=no` (dmpbench bench does), "
                "or pass --instructions-native"
            )
        self.records: dict[str, dict[str, Any]] = {}
        self._harness: dict[int, str] = {}
        self._serial = 0

    def count(
        self,
        key: str,
        fn: Callable[..., Any],
        args: tuple[Any, ...],
        kwargs: dict[str, Any],
        calls: int,
    ) -> str:
        """Count one benchmark (and, once per call count, the empty harness); its label."""
        if calls not in self._harness:
            for _ in range(WARMUP_CALLS):  # specialized like the benchmarks' loops
                _calls(_empty, (), {}, calls)
            label = self._label(f"{HARNESS}x{calls}")
            _count(self.client, label, _empty, (), {}, calls)
            self._harness[calls] = label
        label = self._label(key)
        _count(self.client, label, fn, args, kwargs, calls)
        return label

    def _label(self, key: str) -> str:
        self._serial += 1
        return f"dmpbench:{self._serial}:{key.encode('ascii', 'backslashreplace').decode()}"

    def record(self, key: str, label: str, calls: int, extra_info: dict[str, Any]) -> None:
        """Remember which dump holds ``key`` and how many calls it counted."""
        if key in self.records:
            raise pytest.UsageError(f"two benchmarks are named {key!r}")
        self.records[key] = {
            "label": label,
            "calls": calls,
            "harness": self._harness[calls],
            "extra_info": _jsonable(extra_info),
        }

    @pytest.fixture
    def benchmark(self, request: pytest.FixtureRequest) -> InstructionBenchmark:
        """The counting ``benchmark`` fixture (replaces pytest-benchmark's)."""
        marker = request.node.get_closest_marker(MARKER)
        opts = dict(marker.kwargs) if marker is not None else {}
        calls, warmup = opts.pop("calls", None), opts.pop("warmup", None)
        if opts:
            raise pytest.UsageError(f"{request.node.nodeid}: {MARKER}() takes calls, warmup")
        for name, value, low in (("calls", calls, 1), ("warmup", warmup, 0)):
            if value is not None and (not isinstance(value, int) or value < low):
                raise pytest.UsageError(
                    f"{request.node.nodeid}: {MARKER}({name}=) must be >= {low}"
                )
        return InstructionBenchmark(benchmark_key(request.node.nodeid), self, calls, warmup)

    def pytest_sessionfinish(self, session: pytest.Session) -> None:
        self.out.parent.mkdir(parents=True, exist_ok=True)
        data = {"native": self.native, "benchmarks": self.records}
        self.out.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


def _jsonable(info: dict[str, Any]) -> dict[str, Any]:
    try:
        json.dumps(info)
    except TypeError:
        return {k: repr(v) for k, v in info.items()}
    return dict(info)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", f"{MARKER}(calls=N, warmup=M): counted and warm-up calls in dmpbench bench"
    )
    out = config.getoption("instructions_out")
    if not out:
        return
    if not config.pluginmanager.is_blocked(PYTEST_BENCHMARK):
        raise pytest.UsageError(
            "--instructions-out replaces pytest-benchmark's fixture: add -p no:benchmark"
        )
    config.addinivalue_line("markers", "benchmark: pytest-benchmark settings (ignored here)")
    config.pluginmanager.register(
        CountingSession(
            Path(out),
            config.getoption("instructions_calls"),
            config.getoption("instructions_native"),
        ),
        "dmpbench-instructions",
    )
