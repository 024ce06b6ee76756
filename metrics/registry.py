"""The metric registry.

A metric is a pure function of one :class:`dmpbench.scenarios.scenario.CellResult`
(trajectory, scenario, demo, step times) returning a float or a mapping of
sub-names to floats (``{"x": 1.0}`` from metric ``amplitude_ratio`` becomes the
row ``amplitude_ratio.x``).  A metric that does not apply to a cell raises
:class:`NotApplicable` with the reason; the runner records NaN and the note.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from ..scenarios.scenario import CellResult

MetricValue = float | Mapping[str, float]
MetricFn = Callable[[CellResult], MetricValue]


class NotApplicable(Exception):
    """A metric does not apply to a cell; the message says why."""


@dataclass(frozen=True)
class Metric:
    """A registered metric."""

    name: str
    fn: MetricFn
    description: str
    units: str


_METRICS: dict[str, Metric] = {}


def _load_plugins() -> None:
    """Discover the ``dmpbench.metrics`` entry points once (lazily, on first lookup)."""
    from .plugins import load_metric_plugins

    load_metric_plugins()


def _qualified(fn: Callable[..., object]) -> str:
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def metric(name: str, description: str = "", units: str = "") -> Callable[[MetricFn], MetricFn]:
    """Decorator registering ``fn`` as metric ``name``.

    Registering the same function again (or, after a module reload, the
    module-level function of the same module and qualified name) replaces the
    entry; lambdas and nested functions must be the identical object.

    Raises
    ------
    ValueError
        If ``name`` is empty, or another function is already registered under
        it (a plug-in must not silently change a metric reports are built on).
    """
    if not name or not isinstance(name, str):
        raise ValueError(f"a metric needs a non-empty name, got {name!r}")

    def deco(fn: MetricFn) -> MetricFn:
        existing = _METRICS.get(name)
        if existing is not None and existing.fn is not fn:
            where = _qualified(fn)
            if "<" in where or _qualified(existing.fn) != where:  # <lambda>, <locals>
                raise ValueError(
                    f"metric name '{name}' is already registered by {_qualified(existing.fn)}; "
                    f"cannot register {where} under it"
                )
        _METRICS[name] = Metric(name, fn, description or (fn.__doc__ or "").strip(), units)
        return fn

    return deco


def unregister(name: str) -> None:
    """Remove the metric ``name`` from the registry (for tests and plug-in reloading)."""
    _METRICS.pop(name, None)


def get(name: str) -> Metric:
    """Return the metric ``name``; ``ValueError`` lists the known ones."""
    if name not in _METRICS:
        _load_plugins()
    try:
        return _METRICS[name]
    except KeyError:
        raise ValueError(f"unknown metric '{name}'; available: {', '.join(available())}") from None


def available() -> list[str]:
    """Sorted metric names (built-ins and plug-ins)."""
    _load_plugins()
    return sorted(_METRICS)


def evaluate(cell: CellResult, names: list[str] | None = None) -> list[tuple[str, float, str]]:
    """Compute metrics for ``cell`` as ``(metric, value, note)`` rows.

    Cells that did not run give one NaN row per metric with the cell's note.
    A metric raising :class:`NotApplicable` gives NaN with its reason.
    """
    rows: list[tuple[str, float, str]] = []
    for name in names or available():
        m = _METRICS[name] if name in _METRICS else get(name)
        if cell.status != "ok" or cell.trajectory is None:
            rows.append((name, math.nan, cell.note or cell.status))
            continue
        try:
            value = m.fn(cell)
        except NotApplicable as exc:
            rows.append((name, math.nan, str(exc)))
            continue
        if isinstance(value, Mapping):
            for sub, v in value.items():
                rows.append((f"{name}.{sub}", float(v), ""))
        else:
            rows.append((name, float(value), ""))
    return rows
