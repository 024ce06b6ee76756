"""Scenarios: declarative generalization tasks that drive the variants.

Importing the package registers the paper's scenario grid (:mod:`scenarios.paper`).
"""

from scenarios import paper as paper  # registers the paper scenarios and the "paper" suite
