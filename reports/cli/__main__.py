"""``python -m dmpbench.reports.cli``: the ``dmpbench`` command."""

import sys

from dmpbench.reports.cli import main

sys.exit(main())
