"""A variant that leaves via-points out: each point keeps its own phase in the cell's record."""

from __future__ import annotations

import numpy as np
from dmpbench.engine.cell import _phases_by_point


class _LeavesOut:
    def __init__(self) -> None:
        self.via_point_indices = {"g": np.array([0, 2]), "h": np.array([], dtype=np.intp)}


def test_a_left_out_point_gets_no_phase_and_the_others_keep_theirs() -> None:
    phases = {"g": np.array([0.3, 0.8]), "h": np.array([])}
    assert _phases_by_point(phases, _LeavesOut()) == {"g": [0.3, None, 0.8], "h": []}


def test_a_variant_without_indices_lists_its_phases_as_they_are() -> None:
    assert _phases_by_point({"g": [0.1, 0.2]}, object()) == {"g": [0.1, 0.2]}


def test_the_variants_warnings_are_kept_in_the_cell_record() -> None:
    import warnings

    from dmpbench.engine.cell import _record_warnings
    from dmpbench.scenarios.scenario import CellResult
    from dmpbench.variants.dmp_pp.primitive import ViaPointsLeftOut

    cell = CellResult(None, "dmp_pp", None, None, np.empty(0))  # type: ignore[arg-type]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(3):
            warnings.warn("group 'g': points [0] left out", ViaPointsLeftOut, stacklevel=1)
    with warnings.catch_warnings(record=True) as passed_on:
        warnings.simplefilter("always")
        _record_warnings(cell, [*caught, *_other_warning()])
    assert cell.info["warnings"] == [
        {"warning": "ViaPointsLeftOut: group 'g': points [0] left out", "count": 3}
    ]
    assert [str(w.message) for w in passed_on] == ["not the variant's"]


def _other_warning() -> list:
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.warn("not the variant's", RuntimeWarning, stacklevel=1)
    return list(caught)
