"""``results.csv``: its columns, the states of missing values and the NaN rule.

NaN rule (one for every reader and writer)
    A metric value that does not exist is written as the literal
    :data:`NAN_TEXT` ``NaN``, its ``state`` column names why
    (:data:`MISSING_STATES`): ``n/a`` (does not apply to this variant or
    scenario), ``not reached`` (the motion never reached what the metric
    measures), ``failed`` or ``timed out`` (the cell did not run to its end) or
    ``undefined`` (the metric gave NaN without saying why), and its note says
    why.  On reading, only the ``value`` column can be NaN: the texts of
    :data:`NA_TEXTS` read as NaN, anything else must parse as a float (``inf``
    does); a file without the ``state`` column (written before the states)
    gets one by :func:`missing_state`; other columns are text as written, and
    an empty or missing ``note`` is ``""``, never NaN.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .names import RESULTS_FILE

if TYPE_CHECKING:  # imported where a file is read: writing a run does not need pandas
    import pandas as pd

#: Columns of ``results.csv``: ``state`` names why a value is missing (``""`` for a number).
RESULT_COLUMNS = ("scenario", "variant", "metric", "value", "note", "state")
#: The columns of run directories written before the states (still read).
LEGACY_RESULT_COLUMNS = RESULT_COLUMNS[:5]
#: State of a value that does not apply to the variant or the scenario.
NOT_APPLICABLE = "n/a"
#: State of a value the motion never got to (the goal was never reached and held).
NOT_REACHED = "not reached"
#: State of every value of a cell that failed (an error, a non-finite state).
FAILED = "failed"
#: State of every value of a cell stopped at its time limit.
TIMED_OUT = "timed out"
#: State of a NaN value a metric returned without saying why.
UNDEFINED = "undefined"
#: Why a metric value is missing: written in its ``value`` field, with the reason as note.
MISSING_STATES = (NOT_APPLICABLE, NOT_REACHED, FAILED, TIMED_OUT, UNDEFINED)
#: The state of every value of a cell that did not run, by the cell's status.
CELL_STATES = {"not_applicable": NOT_APPLICABLE, "failed": FAILED, "timed_out": TIMED_OUT}
#: How a NaN value was written before the states (still read: old run directories).
NAN_TEXT = "NaN"
#: Texts of the ``value`` column read as NaN.
NA_TEXTS = frozenset({"NaN", "nan", "", "n/a"})
#: Note given to a NaN metric value that came without one (state :data:`UNDEFINED`).
NAN_NOTE = "metric value is NaN (undefined for this run)"


@dataclass(frozen=True)
class ResultRow:
    """One row of ``results.csv``; ``state`` is ``""`` for a number, else why it is missing."""

    scenario: str
    variant: str
    metric: str
    value: float
    note: str = ""
    state: str = ""


def format_value(value: float | str) -> tuple[str, str]:
    """``(value, state)`` fields of a value as written.

    A number is its shortest exact ``repr`` with state ``""``; a missing
    value is :data:`NAN_TEXT` with its state: ``value`` itself when it is a
    state name (:data:`MISSING_STATES`), :data:`UNDEFINED` for a NaN number.

    Raises
    ------
    ValueError
        If ``value`` is a string that is not a state name.
    """
    if isinstance(value, str):
        if value not in MISSING_STATES:
            states = ", ".join(MISSING_STATES)
            raise ValueError(f"a missing value's state must be one of {states}, got {value!r}")
        return NAN_TEXT, value
    v = float(value)
    return (NAN_TEXT, UNDEFINED) if math.isnan(v) else (repr(v), "")


def parse_value(text: str) -> float:
    """A ``value`` field as read (:data:`NA_TEXTS` are NaN).

    Raises
    ------
    ValueError
        If ``text`` is neither a float nor one of :data:`NA_TEXTS`.
    """
    s = str(text).strip()
    return math.nan if s in NA_TEXTS else float(s)


def missing_state(text: str, note: str = "") -> str:
    """The state of a ``value`` field of a file without ``state`` (written before the states).

    ``""`` for a number; a missing value is :data:`UNDEFINED` when its note is
    :data:`NAN_NOTE`, else :data:`NOT_APPLICABLE`, which is how such
    directories always rendered it (they did not record the difference).
    """
    if str(text).strip() not in NA_TEXTS:
        return ""
    return UNDEFINED if note == NAN_NOTE else NOT_APPLICABLE


def csv_field(value: Any) -> str:
    """``value`` as one ``results.csv`` field: quoted (RFC 4180) when it holds ``,"`` or a line
    break."""
    s = str(value)
    if "," in s or '"' in s or "\n" in s or "\r" in s:
        s = '"' + s.replace('"', '""') + '"'
    return s


def rows_to_csv(rows: Iterable[Sequence[Any]]) -> str:
    """``results.csv`` text of ``(scenario, variant, metric, value, note)`` rows, header first.

    ``value`` is a number or the state of a missing value (:func:`format_value`).
    """
    lines = [",".join(RESULT_COLUMNS)]
    field = csv_field
    for scenario, variant, metric, value, note in rows:
        text, state = format_value(value)
        lines.append(
            f"{field(scenario)},{field(variant)},{field(metric)},"
            f"{field(text)},{field(note)},{field(state)}"
        )
    return "\n".join(lines) + "\n"


def read_results_file(path: str | Path) -> pd.DataFrame:
    """Read a results CSV with the NaN rule (``value`` float, other columns text).

    The frame has the file's columns, ``state`` included: ``""`` where
    ``value`` is a number, the missing value's state otherwise (a file
    without the column gets it from :func:`missing_state`).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If a key column is missing or a value is not a number.
    """
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: not a dmpbench results directory")
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    missing = [c for c in RESULT_COLUMNS[:4] if c not in df.columns]
    if missing:
        raise ValueError(f"{path} lacks the columns {missing}")
    if "note" not in df.columns:
        df["note"] = ""
    text = df["value"].str.strip()
    if "state" not in df.columns:  # written before the states
        df["state"] = [missing_state(t, n) for t, n in zip(text, df["note"], strict=True)]
    bad_state = set(df["state"]) - {"", *MISSING_STATES}
    if bad_state:
        states = ", ".join(MISSING_STATES)
        raise ValueError(f"{path}: state {sorted(bad_state)[0]!r} is not one of {states}")
    try:
        df["value"] = pd.to_numeric(text.where(~text.isin(NA_TEXTS)), errors="raise")
    except (ValueError, TypeError):
        bad = next(t for t in text if t not in NA_TEXTS and not _is_float(t))
        raise ValueError(f"{path}: value {bad!r} is not a number (NaN is written NaN)") from None
    df["value"] = df["value"].astype(float)
    return df


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_results(run_dir: str | Path) -> pd.DataFrame:
    """``results.csv`` of run directory ``run_dir`` as a DataFrame (see the NaN rule)."""
    return read_results_file(Path(run_dir) / RESULTS_FILE)
