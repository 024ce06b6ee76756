"""The run directory: its files, how they are written and read, the NaN rule, the fingerprint.

Everything that touches a run directory goes through this package: the sweep
writes cells with :func:`write_cell` and the directory's summary files with
:func:`assemble_results` / :func:`write_meta`; reports, comparisons and figures
read it with :func:`read_results` or, as typed objects,
:func:`dmpbench.engine.results.open_run`; who may write or clear a directory is
:mod:`dmpbench.engine.ownership`.  The format is documented in ``docs/run-directory.md``.

The NaN rule, one for every reader and writer of a metric value, is
:mod:`.results_csv`'s.

The parts, one responsibility each (every name is re-exported here, the import path
``dmpbench.engine.store`` of the whole API):

- :mod:`.names`: the files and folders of a run directory, a cell's key and file paths;
- :mod:`.files`: atomic writes, JSON files, checksums;
- :mod:`.results_csv`: ``results.csv``, the missing-value states and the NaN rule;
- :mod:`.trajectories`: trajectory CSV files;
- :mod:`.cells`: a cell's files, written with their checksums and validated when read;
- :mod:`.meta`: ``meta.json`` and the cell fingerprint.
"""

from .cells import (
    CellFiles,
    assemble_results,
    count_csv_rows,
    encode_cell,
    read_cell,
    read_record,
    record_sha256,
    store_cell,
    write_cell,
)
from .files import (
    atomic_write,
    npy_bytes,
    read_json,
    read_text,
    save_npy,
    sha256_bytes,
    sha256_file,
    sha256_text,
    write_bytes,
    write_json,
    write_text,
)
from .meta import (
    META_CELL_KEYS,
    fingerprint,
    write_meta,
)
from .names import (
    CELL_SCHEMA,
    CELLS_DIR,
    CODE_FILE,
    LAYOUT,
    LOCK_FILE,
    MANIFEST_FILE,
    MARKER_FILE,
    META_FILE,
    RESULTS_FILE,
    STEP_TIMES_DIR,
    TRAJECTORIES_DIR,
    cell_files,
    cell_key,
    step_times_path,
    trajectory_path,
)
from .results_csv import (
    CELL_STATES,
    FAILED,
    LEGACY_RESULT_COLUMNS,
    MISSING_STATES,
    NA_TEXTS,
    NAN_NOTE,
    NAN_TEXT,
    NOT_APPLICABLE,
    NOT_REACHED,
    RESULT_COLUMNS,
    TIMED_OUT,
    UNDEFINED,
    ResultRow,
    csv_field,
    format_value,
    missing_state,
    parse_value,
    read_results,
    read_results_file,
    rows_to_csv,
)
from .trajectories import (
    read_trajectory,
    trajectory_columns,
    trajectory_text,
    write_trajectory,
)

__all__ = [
    "CELLS_DIR",
    "CELL_SCHEMA",
    "CELL_STATES",
    "CODE_FILE",
    "FAILED",
    "LAYOUT",
    "LEGACY_RESULT_COLUMNS",
    "LOCK_FILE",
    "MANIFEST_FILE",
    "MARKER_FILE",
    "META_CELL_KEYS",
    "META_FILE",
    "MISSING_STATES",
    "NAN_NOTE",
    "NAN_TEXT",
    "NA_TEXTS",
    "NOT_APPLICABLE",
    "NOT_REACHED",
    "RESULTS_FILE",
    "RESULT_COLUMNS",
    "STEP_TIMES_DIR",
    "TIMED_OUT",
    "TRAJECTORIES_DIR",
    "UNDEFINED",
    "CellFiles",
    "ResultRow",
    "assemble_results",
    "atomic_write",
    "cell_files",
    "cell_key",
    "count_csv_rows",
    "csv_field",
    "encode_cell",
    "fingerprint",
    "format_value",
    "missing_state",
    "npy_bytes",
    "parse_value",
    "read_cell",
    "read_json",
    "read_record",
    "read_results",
    "read_results_file",
    "read_text",
    "read_trajectory",
    "record_sha256",
    "rows_to_csv",
    "save_npy",
    "sha256_bytes",
    "sha256_file",
    "sha256_text",
    "step_times_path",
    "store_cell",
    "trajectory_columns",
    "trajectory_path",
    "trajectory_text",
    "write_bytes",
    "write_cell",
    "write_json",
    "write_meta",
    "write_text",
    "write_trajectory",
]
