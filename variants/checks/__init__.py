"""The conformance suite every variant must pass (``dmpbench check``; docs/plugins.md).

:mod:`.suite` runs it, :mod:`.interface` and :mod:`.behaviour` hold the checks,
:mod:`.tasks` the synthetic demos they run on, :mod:`.support` their machinery.
"""

from .suite import CHECK_TIME_LIMIT, CheckReport, CheckResult, ConformanceError, check_variant

__all__ = ["CHECK_TIME_LIMIT", "CheckReport", "CheckResult", "ConformanceError", "check_variant"]
