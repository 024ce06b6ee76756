"""Failures named in words, read from a cell's metric values (the verdict's ``fails`` column).

:func:`failures` is the one place that decides whether a cell *overscales*,
*freezes*, *mirrors*, *does not settle*, *steps in acceleration*, *jumps in position* or
*misreports its state*; each kind reads one metric
row against a documented threshold (:data:`FAILURE_KINDS`,
docs/method-metrics.md §8).  Another kind is one more entry there.  A value may
be a word (a cell state such as ``not reached``); words never count.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

#: Shown for a value that does not apply.
NA = "n/a"

Value = float | str


@dataclass(frozen=True)
class FailureKind:
    """A failure named in words, found from one metric row of a cell.

    Attributes
    ----------
    word : str
        What the report says (``"overscales"``).
    row : str
        The metric row it is read from.
    test : callable
        ``test(value) -> bool``: the value shows the failure.
    rule : str
        The threshold in words (the report's legend).
    """

    word: str
    row: str
    test: Callable[[float], bool]
    rule: str


#: The failure kinds :func:`failures` looks for, in report order.  A new kind is one more
#: entry here (docs/method-metrics.md §8 gives the reasons for the thresholds).
FAILURE_KINDS: tuple[FailureKind, ...] = (
    FailureKind(
        "overscales",
        "amplitude_ratio.overscaling",
        lambda v: v > 5.0,
        "overscaling O > 5 (the motion spans more than 5× the demo's extent)",
    ),
    FailureKind(
        "freezes",
        "amplitude_ratio.overscaling",
        lambda v: v < 0.05,
        "O < 0.05 (it moves less than 5 % of the demo's extent)",
    ),
    FailureKind(
        "mirrors",
        "mirroring.corr",
        lambda v: v < -0.5,
        "shape correlation with the demo < −0.5 on some DoF",
    ),
    FailureKind(
        "does not settle",
        "failure.goal_not_reached",
        lambda v: v > 0.5,
        "the goal is not reached and kept by the end of the run (within 1 mm at under "
        "5 mm/s, the executed velocity: `goal_not_reached`, §1.8)",
    ),
    FailureKind(
        "steps in acceleration",
        "acceleration_jump.ratio",
        lambda v: v > 20.0,
        "acceleration step at an event > 20× the run's typical step",
    ),
    FailureKind(
        "jumps in position",
        "failure.position_jump",
        lambda v: v > 0.5,
        "the position jumps at an event (`position_jump` ratio > 1, docs/method-metrics.md §1.8)",
    ),
    FailureKind(
        "misreports its state",
        "failure.inconsistent_state",
        lambda v: v > 0.5,
        "the reported velocity or acceleration does not match the positions (§1.8)",
    ),
)
#: Every failure word.
FAILURE_WORDS: tuple[str, ...] = tuple(dict.fromkeys(k.word for k in FAILURE_KINDS))
#: The word of each failure verdict reason (``failure.<reason>`` rows, §1.8): one name per
#: failure in every report.
REASON_WORDS: dict[str, str] = {
    k.row.removeprefix("failure."): k.word for k in FAILURE_KINDS if k.row.startswith("failure.")
}


def as_value(raw: Any) -> Value:
    """A result cell as a float, or as the word it holds (any non-numeric state string)."""
    if isinstance(raw, str):
        text = raw.strip()
        if text in ("", "NaN", "nan", NA):
            return math.nan
        try:
            return float(text)
        except ValueError:
            return text
    try:
        return float(raw)
    except (TypeError, ValueError):
        return str(raw)


def is_number(value: Value) -> bool:
    """True for a finite or infinite float (not NaN, not a word)."""
    return isinstance(value, float) and not math.isnan(value)


def failures(values: Mapping[str, Value], kinds: Sequence[str] = FAILURE_WORDS) -> list[str]:
    """The failures (words of :data:`FAILURE_KINDS`) the metric values of one cell show.

    Parameters
    ----------
    values : mapping of str to float or str
        Metric row -> value of one (scenario, variant) cell; missing rows,
        NaN and words do not count.
    kinds : sequence of str
        The failure words to look for (default: all).

    Returns
    -------
    list of str
        Each failure found, once, in :data:`FAILURE_KINDS` order.
    """
    found: list[str] = []
    for k in FAILURE_KINDS:
        v = values.get(k.row, math.nan)
        if k.word in kinds and k.word not in found and is_number(v) and k.test(float(v)):
            found.append(k.word)
    return found
