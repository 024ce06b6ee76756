"""The example plug-in (``examples/dmpbench-linear-baseline``) registered from a plug-in file.

:func:`linear_plugin_file` writes a ``--plugin`` file that imports the example's
``LinearInterpolation`` (variant ``linear``, label "Min-jerk line") from the
repository and registers it; :func:`forget_plugin` undoes what loading it did.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from dmpbench import plugins, variants

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE_SRC = ROOT / "examples" / "dmpbench-linear-baseline" / "src"
NAME, LABEL = "linear", "Min-jerk line"


def linear_plugin_file(folder: Path) -> Path:
    """A plug-in file in ``folder`` registering the example's variant."""
    path = folder / "linear_plugin.py"
    path.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(EXAMPLE_SRC)!r})\n"
        "from dmpbench import variants\n"
        "from dmpbench_linear.variant import LinearInterpolation\n"
        "variants.register(LinearInterpolation)\n"
    )
    return path


def forget_plugin() -> None:
    """Unregister ``linear`` and forget the plug-in modules and files loaded."""
    if NAME in variants.available():
        variants.unregister(NAME)
    for mod in [m for m in sys.modules if m.startswith(("dmpbench_plugin_", "dmpbench_linear"))]:
        del sys.modules[mod]
    if str(EXAMPLE_SRC) in sys.path:
        sys.path.remove(str(EXAMPLE_SRC))
    os.environ.pop(plugins.PLUGIN_FILES_ENV, None)
    plugins.reset()
