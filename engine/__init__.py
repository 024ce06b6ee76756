"""The run engine: cells, sweeps and run directories, between the scenarios and the metrics.

A cell runs one scenario on one variant (:mod:`.cell`, :mod:`.compute`); a sweep
runs a grid of cells through an executor (:mod:`.sweep`, :mod:`.workers`,
:mod:`.executors`) into a run directory (:mod:`.store`, :mod:`.ownership`,
:mod:`.history`, :mod:`.provenance`), read back whole and checked
(:mod:`.results`, :mod:`.integrity`).
"""

if __name__ != "dmpbench.engine":  # pragma: no cover - only a wrong import path gets here
    raise ImportError(
        "import this package as 'dmpbench.engine', not as '" + __name__ + "' "
        "(a second copy from the repository root would shadow the installed package)"
    )
