"""Scenarios: declarative generalization tasks that drive the variants.

Importing the package registers the paper's scenario grid (:mod:`dmpbench.scenarios.paper`).
"""

if __name__ != "dmpbench.scenarios":  # pragma: no cover - only a wrong import path gets here
    raise ImportError(
        "import this package as 'dmpbench.scenarios', not as '" + __name__ + "' "
        "(a second copy from the repository root would shadow the installed package)"
    )


from . import kinematic_limits as kinematic_limits  # Fig. 6 kinematic limits
from . import lasa as lasa  # the LASA demo source and the lazily provided "lasa" suite
from . import paper as paper  # registers the paper scenarios and the "paper" suite
from . import perturbation as perturbation  # the plant-perturbed demos, "perturbation" suite
from . import pose as pose  # pose packing scenarios and the "pose" suite
