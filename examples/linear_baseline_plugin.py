"""The example plug-in as a plug-in *file*: ``dmpbench reproduce --plugin THIS_FILE``.

It registers the minimum-jerk line of ``examples/dmpbench-linear-baseline`` without
installing that package, so that its row appears in the report next to the built-in
variants (verdict, tables, rankings).  Installed with ``pip install``, the package's
entry point registers it instead and no ``--plugin`` is needed.
"""

from __future__ import annotations

import sys
from pathlib import Path

from dmpbench import variants

_SRC = Path(__file__).resolve().parent / "dmpbench-linear-baseline" / "src"
if str(_SRC) not in sys.path:
    sys.path.insert(0, str(_SRC))

from dmpbench_linear.variant import LinearInterpolation  # noqa: E402

if LinearInterpolation.name not in variants.available():  # installed: its entry point did it
    variants.register(LinearInterpolation)
