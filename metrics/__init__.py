"""Metrics computed from executed trajectories.

Importing :mod:`dmpbench.metrics` registers the built-in metrics (:mod:`dmpbench.metrics.builtin`;
its docstring states the derivative, alignment and naming conventions).  Use
:func:`dmpbench.metrics.registry.evaluate` to compute them for a cell.
"""

if __name__ != "dmpbench.metrics":  # pragma: no cover - only a wrong import path gets here
    raise ImportError(
        "import this package as 'dmpbench.metrics', not as '" + __name__ + "' "
        "(a second copy from the repository root would shadow the installed package)"
    )


from . import builtin
from . import kinematic_limits as kinematic_limits  # Fig. 6 limit metrics (M14)
from . import perturbation as perturbation  # recovery through a perturbed plant
from . import pose as pose  # orientation metrics
from .registry import MissingValue, NotApplicable, NotReached, available, evaluate, get, metric

__all__ = [
    "MissingValue",
    "NotApplicable",
    "NotReached",
    "available",
    "builtin",
    "evaluate",
    "get",
    "metric",
]
