"""The LASA tables as readers see them: labels, arrows and units, the best value in bold."""

from __future__ import annotations

import numpy as np
import pandas as pd
from dmpbench.reports.lasa_tables import Columns, best_rows, labelled_latex, labelled_markdown
from hypothesis import given, settings
from hypothesis import strategies as st


def _table(values: list[float], column: str = "median") -> pd.DataFrame:
    index = pd.Index([f"v{i}" for i in range(len(values))], name="variant")
    return pd.DataFrame({column: values, "cells": [3.0] * len(values)}, index=index)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-5.0, 5.0) | st.just(float("nan")), min_size=1, max_size=8),
    st.sampled_from(["lower", "higher", "one"]),
)
def test_the_bold_rows_are_those_with_the_best_value(values: list[float], how: str) -> None:
    table = _table(values)
    best = best_rows(table, Columns(directions={"median": how}))["median"]
    x = np.asarray(values, dtype=float)
    ok = np.isfinite(x)
    if not ok.any():
        assert best == set()
        return
    bad = {"lower": x, "higher": -x, "one": np.abs(x - 1.0)}[how]
    top = bad[ok].min()  # ties within 1e-12 relative: values equal but for rounding
    assert best == {i for i in np.flatnonzero(ok) if bad[i] <= top + 1e-12 * abs(top)}
    assert any(bad[i] == top for i in best)


def test_markdown_has_labels_arrows_units_and_bold_best_only_where_a_direction_is() -> None:
    table = _table([0.3, 0.1]).rename(index={"v0": "dmp", "v1": "dmp_pp"})
    cols = Columns(directions={"median": "lower"}, units={"median": "m"}, titles={"cells": "n"})
    md = labelled_markdown(table, cols)
    assert md.splitlines()[0] == "| variant | median ↓ [m] | n |"
    assert "| DMP++ (`dmp_pp`) | **0.1** | 3 |" in md
    assert "| DMP (`dmp`) | 0.3 | 3 |" in md  # no direction on the counts: nothing bold


def test_latex_is_booktabs_with_escaped_labels_and_textbf_best() -> None:
    table = _table([1.0, float("nan")], column="ratio").rename(index={"v0": "dmp_rot"})
    tex = labelled_latex(table, Columns(directions={"ratio": "one"}), "cap_x", "tab:x")
    assert "\\toprule" in tex and "\\bottomrule" in tex and "\\caption{cap\\_x}" in tex
    assert "ratio $\\to 1$ & cells" in tex
    assert "DMP-rot & \\textbf{1} & 3" in tex
    assert "v1 & n/a & 3" in tex


def test_an_unranked_entry_is_never_marked_best() -> None:
    table = _table([0.1, 0.3]).rename(index={"v0": "mp_dmp@defaults", "v1": "mp_dmp"})
    best = best_rows(table, Columns(directions={"median": "lower"}))
    assert best["median"] == {1}  # the library-default entry's smaller value is not "best"
