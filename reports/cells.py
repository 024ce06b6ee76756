"""How one table cell prints: a value, or the state of a missing value.

A metric value that does not exist carries its state (docs/run-directory.md
§2): ``n/a`` (does not apply), ``not reached``, ``failed``, ``timed out`` or
``undefined``.  Every table (CSV, Markdown, LaTeX, the headline and summary
tables of :mod:`dmpbench.reports.tables`) prints that state where the value
would be, so "does not apply" and "the variant failed here" never look alike.
"""

from __future__ import annotations

import math

import pandas as pd

from ..engine import store

#: How a missing value prints when its state is not known (a frame without ``state``).
NA = store.NOT_APPLICABLE


def format_value(value: float, digits: int = 4) -> str:
    """``digits`` significant digits; integers without decimals; NaN as ``n/a``.

    Examples
    --------
    >>> format_value(1080.43), format_value(4.0), format_value(float("nan"))
    ('1080', '4', 'n/a')
    """
    v = float(value)
    if math.isnan(v):
        return NA
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == int(v) and abs(v) < 1e6:
        return str(int(v))
    return f"{v:.{digits}g}"


def shown_value(value: float, state: str, digits: int = 4) -> str:
    """A table cell: the value (:func:`format_value`), or the state of a missing one.

    Examples
    --------
    >>> shown_value(float("nan"), "not reached"), shown_value(0.5, "")
    ('not reached', '0.5')
    """
    return format_value(value, digits) if not math.isnan(value) else (state or NA)


def states_like(table: pd.DataFrame, states: pd.DataFrame | None) -> list[list[str]]:
    """The states of ``table``'s cells as rows of text (all ``n/a`` without ``states``)."""
    if states is None:
        return [[NA] * len(table.columns) for _ in table.index]
    filled = states.reindex_like(table).astype(object).fillna(NA)
    return [[str(x) for x in row] for row in filled.to_numpy()]


def to_csv_text(table: pd.DataFrame, states: pd.DataFrame | None = None) -> str:
    """CSV of a variant × scenario table: values with 10 significant digits, missing as states."""
    rows = [
        [f"{v:.10g}" if not math.isnan(v) else (st or NA) for v, st in zip(row, sr, strict=True)]
        for row, sr in zip(table.to_numpy(float), states_like(table, states), strict=True)
    ]
    return pd.DataFrame(rows, index=table.index, columns=table.columns).to_csv()


def state_words(results: pd.DataFrame) -> pd.DataFrame:
    """``results`` with each missing value that failed (any state but ``n/a``) as its state word.

    The verdict and the metric tables show a value that is a word as that word, and leave out
    what does not apply; so ``not reached``, ``failed``, ``timed out`` and ``undefined`` stay
    visible while ``n/a`` cells are counted as not applying.  A frame without a ``state``
    column is returned unchanged.

    Examples
    --------
    >>> df = pd.DataFrame({"value": [0.5, float("nan"), float("nan")],
    ...                    "state": ["", "not reached", "n/a"]})
    >>> state_words(df)["value"].tolist()
    [0.5, 'not reached', nan]
    """
    if "state" not in results.columns:
        return results
    value = results["value"]
    numeric = pd.to_numeric(value, errors="coerce")
    state = results["state"].fillna("").astype(str)
    failed = numeric.isna() & ~state.isin(["", NA])
    if not failed.any():
        return results
    out = results.copy()
    out["value"] = value.astype(object).where(~failed, state)
    return out
