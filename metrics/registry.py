"""The metric registry, and what each metric declares about itself.

A metric is a pure function of one :class:`dmpbench.scenarios.scenario.CellResult`
(trajectory, scenario, demo, step times) returning a float or a mapping of
sub-names to floats (``{"x": 1.0}`` from metric ``amplitude_ratio`` becomes the
row ``amplitude_ratio.x``).  A metric that does not apply to a cell raises
:class:`NotApplicable` with the reason; the runner records ``n/a`` and the note.

Every metric declares (:func:`metric`) its units, which way is better for its
rows (:data:`DIRECTIONS`: ``"lower"`` for errors, ``"higher"`` for scores and
pass flags, ``"one"`` for ratios to the demonstration, ``"neutral"`` for values
that only describe the run), per sub-row where they differ, and whether it is
a timing (wall time: machine-dependent, left out of comparisons).  A value
that does not exist is a :class:`MissingValue` naming why: :class:`NotApplicable`
(``n/a``) or :class:`NotReached` (``not reached``).  Reports read
these declarations through :func:`direction` and :func:`is_timing`.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, Literal

from ..engine.store import CELL_STATES, FAILED, NOT_APPLICABLE, NOT_REACHED, UNDEFINED
from ..registry import Registry, qualified_name
from ..scenarios.scenario import CellResult
from .memo import evaluating

MetricValue = float | Mapping[str, "float | MissingValue"]
MetricFn = Callable[[CellResult], MetricValue]
Direction = Literal["lower", "higher", "one", "neutral"]
#: The directions a metric row can declare.
DIRECTIONS: tuple[str, ...] = ("lower", "higher", "one", "neutral")
#: Entry-point group of metric plug-ins.
METRICS_GROUP = "dmpbench.metrics"


class MissingValue(Exception):
    """A metric value that does not exist, and why (the message).

    Raised by a metric for all its rows, or returned as the value of one
    sub-row (``{"overrun": NotReached("...")}``); the runner stores the row
    as the subclass's :attr:`state` (docs/run-directory.md §2) with the
    message as note.
    """

    #: The state written in the row's ``value`` field (``store.MISSING_STATES``).
    state: str = UNDEFINED


class NotApplicable(MissingValue):
    """A metric does not apply to a cell (stored ``n/a``); the message says why."""

    state = NOT_APPLICABLE


class NotReached(MissingValue):
    """The motion never got to what the metric measures (stored ``not reached``).

    E.g. the time the goal is reached, of a motion still moving at its end:
    a failure of the variant in this cell, not a metric that does not apply.
    """

    state = NOT_REACHED


@dataclass(frozen=True)
class Metric:
    """A registered metric and its declaration.

    Attributes
    ----------
    name : str
        Registry name, the prefix of its rows (``name`` or ``name.sub``).
    fn : callable
        ``fn(cell) -> float | {sub: float}``.
    description : str
        One line (the function's docstring when not given).
    units : str
        Units of the rows, as shown in tables (``"m"``, ``"1"``, ``"m, m/s"``).
    better : {"lower", "higher", "one", "neutral"}
        Which way is better for the rows not named in ``sub_better``.
    sub_better : mapping of str to str
        Direction of particular sub-rows (``{"reached": "higher"}``).  A row
        ``name.a.b`` takes the entry ``"a.b"``, else ``"a"``, else ``better``.
    sub_units : mapping of str to str
        Units of particular sub-rows where ``units`` lists several
        (``{"position": "m", "overrun": "s"}``), looked up as ``sub_better``.
    timing : bool
        The rows measure wall time (not reproducible; comparisons leave them out).
    """

    name: str
    fn: MetricFn
    description: str
    units: str
    better: Direction = "lower"
    sub_better: Mapping[str, Direction] = field(default_factory=dict)
    timing: bool = False
    sub_units: Mapping[str, str] = field(default_factory=dict)

    def direction(self, sub: str = "") -> Direction:
        """Which way is better for the row ``name.sub`` (``sub = ""``: the row ``name``)."""
        while sub:
            if sub in self.sub_better:
                return self.sub_better[sub]
            sub = sub.rpartition(".")[0]
        return self.better

    def unit(self, sub: str = "") -> str:
        """Units of the row ``name.sub``: its ``sub_units`` entry, else ``units``.

        A metric whose ``units`` list several (a comma or a parenthesis in
        them) and that declares none for this sub-row gives ``""`` (unknown).
        """
        # a reported (commanded) sub-row has the unit of its executed twin, and a value at
        # one event (``at_1.8s``) that of the maximum over the events
        for prefix in ("commanded.", "commanded_"):
            if sub.startswith(prefix):
                return self.unit(sub[len(prefix) :])
        if _EVENT_SUB.fullmatch(sub):
            sub = "max"
        while sub:
            if sub in self.sub_units:
                return self.sub_units[sub]
            sub = sub.rpartition(".")[0]
        return "" if any(c in self.units for c in ",(") else self.units


#: A sub-row holding a metric's value at one event (``at_1.8s``).
_EVENT_SUB = re.compile(r"at_[0-9.]+s")


def _qualified(fn: Callable[..., object]) -> str:
    return qualified_name(fn) or f"{getattr(fn, '__module__', '?')}.{fn!r}"


def _validate(m: Metric) -> None:
    for how in (m.better, *m.sub_better.values()):
        if how not in DIRECTIONS:
            raise ValueError(
                f"metric '{m.name}': unknown direction {how!r}; use one of {', '.join(DIRECTIONS)}"
            )


def _from_entry_point(ep_name: str, obj: Any) -> list[Metric]:
    """A module registers its metrics on import; a function registers under ``ep_name``."""
    if isinstance(obj, ModuleType):
        return []  # importing the module registered its metrics
    if not callable(obj):
        raise TypeError(f"entry point must name a module or a function, got {obj!r}")
    if any(m.fn is obj for m in METRICS.values()):
        return []  # already registered by its @metric decorator
    return [Metric(ep_name, obj, (obj.__doc__ or "").strip(), "")]


#: The registered metrics by name (a :class:`dmpbench.registry.Registry`; the
#: clash rule compares the functions).
METRICS: Registry[Metric] = Registry(
    "metric",
    group=METRICS_GROUP,
    from_entry_point=_from_entry_point,
    validate=_validate,
    definition=lambda m: m.fn,
    describe=lambda m: _qualified(m.fn),
)
#: The live name -> :class:`Metric` mapping of :data:`METRICS`.
_METRICS: dict[str, Metric] = METRICS.entries


def metric(
    name: str,
    description: str = "",
    units: str = "",
    *,
    better: Direction = "lower",
    sub_better: Mapping[str, Direction] | None = None,
    timing: bool = False,
    sub_units: Mapping[str, str] | None = None,
) -> Callable[[MetricFn], MetricFn]:
    """Decorator registering ``fn`` as metric ``name`` with its declaration.

    Parameters
    ----------
    name : str
        The metric's name (its rows are ``name`` or ``name.<sub>``).
    description : str
        One line; default: the function's docstring.
    units : str
        Units shown in tables.
    better : {"lower", "higher", "one", "neutral"}
        Which way is better (default ``"lower"``: an error or a cost).
    sub_better : mapping, optional
        Directions of the sub-rows that differ from ``better`` (see :class:`Metric`).
    timing : bool
        The metric measures wall time.
    sub_units : mapping, optional
        Units of the sub-rows when ``units`` lists several (see :class:`Metric`).

    Notes
    -----
    Registering the same function again (or, after a module reload, the
    module-level function of the same module and qualified name) replaces the
    entry; lambdas and nested functions must be the identical object.

    Raises
    ------
    ValueError
        If ``name`` is empty, a direction is unknown, or another function is
        already registered under ``name`` (a plug-in must not silently change
        a metric reports are built on).
    """
    if not name or not isinstance(name, str):
        raise ValueError(f"a metric needs a non-empty name, got {name!r}")
    subs = dict(sub_better or {})
    sub_u = dict(sub_units or {})

    def deco(fn: MetricFn) -> MetricFn:
        text = description or (fn.__doc__ or "").strip()
        METRICS.register(Metric(name, fn, text, units, better, subs, timing, sub_u))
        return fn

    return deco


def unregister(name: str) -> None:
    """Remove the metric ``name`` from the registry (for tests and plug-in reloading)."""
    METRICS.unregister(name)


def get(name: str) -> Metric:
    """Return the metric ``name``; ``ValueError`` lists the known ones."""
    return METRICS.get(name)


def available() -> list[str]:
    """Sorted metric names (built-ins and plug-ins)."""
    return METRICS.available()


def _declared(row: str) -> tuple[Metric | None, str]:
    """The metric a result row belongs to (None when not registered) and its sub-name."""
    family, _, sub = row.partition(".")
    if family not in METRICS:
        METRICS.load_plugins()
    return METRICS.entries.get(family), sub


def badness(value: Any, how: str) -> Any:
    """How far ``value`` is from the best for direction ``how``: smaller is better.

    ``lower`` (and ``neutral``, which has no better side) reads the value itself,
    ``higher`` its negative and ``one`` its distance from 1.  ``value`` is a number or a
    numpy array (elementwise).

    >>> badness(0.9, "one"), badness(2.0, "higher"), badness(3.0, "lower")
    (0.09999999999999998, -2.0, 3.0)
    """
    if how not in DIRECTIONS:
        raise ValueError(f"unknown direction {how!r}; use one of {', '.join(DIRECTIONS)}")
    if how == "higher":
        return -value
    if how == "one":
        return abs(value - 1.0)
    return value


def direction(row: str) -> Direction:
    """Which way is better for the result row ``row`` (``"goal_error.reached"``).

    The declaration of its metric (:meth:`Metric.direction`); ``"lower"`` for a
    row of a metric that is not registered.
    """
    m, sub = _declared(row)
    return "lower" if m is None else m.direction(sub)


def unit(row: str) -> str:
    """Units of the result row ``row`` (:meth:`Metric.unit`); ``""`` when not declared."""
    m, sub = _declared(row)
    return "" if m is None else m.unit(sub)


def is_timing(row: str) -> bool:
    """True for the rows of a metric declared ``timing`` (wall time)."""
    m, _ = _declared(row)
    return m is not None and m.timing


def evaluate(
    cell: CellResult, names: list[str] | None = None
) -> list[tuple[str, float | str, str]]:
    """Compute metrics for ``cell`` as ``(metric, value, note)`` rows.

    ``value`` is a number, or the state of a missing value
    (:data:`dmpbench.engine.store.MISSING_STATES`) with the reason as note:
    cells that did not run give one row per metric of the cell's state
    (``n/a``, ``failed``, ``timed out``) with the cell's note; a metric
    raising, or returning for a sub-row, a :class:`MissingValue` (such as
    :class:`NotApplicable` or :class:`NotReached`) gives its state and message.
    The metrics of one cell share what they have in common, computed once
    (:func:`dmpbench.metrics.memo.evaluating`).
    """
    rows: list[tuple[str, float | str, str]] = []
    with evaluating(cell):  # the views several metrics share are computed once (memo.py)
        for name in names or available():
            m = _METRICS[name] if name in _METRICS else get(name)
            if cell.status != "ok" or cell.trajectory is None:
                rows.append((name, CELL_STATES.get(cell.status, FAILED), cell.note or cell.status))
                continue
            try:
                value = m.fn(cell)
            except MissingValue as exc:
                rows.append((name, exc.state, str(exc)))
                continue
            if isinstance(value, Mapping):
                for sub, v in value.items():
                    rows.append(_row(f"{name}.{sub}", v))
            else:
                rows.append(_row(name, value))
    return rows


def _row(name: str, value: float | MissingValue) -> tuple[str, float | str, str]:
    if isinstance(value, MissingValue):
        return name, value.state, str(value)
    return name, float(value), ""
