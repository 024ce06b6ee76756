"""Metrics computed from executed trajectories.

Importing :mod:`metrics` registers the built-in metrics (:mod:`metrics.builtin`;
its docstring states the derivative, alignment and naming conventions).  Use
:func:`metrics.registry.evaluate` to compute them for a cell.
"""

from metrics import builtin
from metrics import limits as limits  # Fig. 6 limit metrics (M14)
from metrics import pose as pose  # orientation metrics
from metrics.registry import NotApplicable, available, evaluate, get, metric

__all__ = ["NotApplicable", "available", "builtin", "evaluate", "get", "metric"]
