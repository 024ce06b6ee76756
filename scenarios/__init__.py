"""Scenarios: declarative generalization tasks that drive the variants.

Importing the package registers the paper's scenario grid (:mod:`scenarios.paper`).
"""

from scenarios import lasa as lasa  # the LASA demo source and the lazily provided "lasa" suite
from scenarios import limits as limits  # Fig. 6 kinematic limits
from scenarios import paper as paper  # registers the paper scenarios and the "paper" suite
from scenarios import pose as pose  # pose packing scenarios and the "pose" suite
