"""Load or compile the machine code of the compiled core (``dmpbench compile``).

The per-step work is compiled (variants/compiled/jit.py) the first time it runs on a
machine and cached on disk (a directory named by the compiled sources' hash); every later
process loads it from there.  :func:`compile_variants` loads every entry point of the
registry (:data:`dmpbench.variants.compiled.entry_points.ENTRY_POINTS`, each with the
signatures it is called with), so that this happens once, at installation (``make
install``), and not inside the first sweep or test (docs/performance.md §2).
``dmpbench compile`` first removes the cache's damaged files
(:func:`dmpbench.variants.compiled.jit.repair_active_cache`, before any compiled code is
loaded), so that it always leaves a cache that verifies.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import time

from ..variants import compiled
from ..variants.compiled.entry_points import ENTRY_POINTS, warm


def compile_variants() -> list[tuple[str, float]]:
    """Load (or compile) every entry point of the registry, module by module.

    Returns
    -------
    list of (str, float)
        What was loaded (a module and its number of signatures) and the seconds it took.
    """
    for info in pkgutil.iter_modules(compiled.__path__):  # every module of the compiled core
        importlib.import_module(f"{compiled.__name__}.{info.name}")
    times = []
    for module in dict.fromkeys(entry.module for entry in ENTRY_POINTS):
        t0 = time.perf_counter()
        count = warm(sys.modules[module])
        what = f"{module.rsplit('.', 1)[-1]} ({count} signatures)"
        times.append((what, time.perf_counter() - t0))
    return times
