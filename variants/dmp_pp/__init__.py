"""DMP++ (Sidiropoulos & Doulgeri): online recursive weight adaptation (docs/method.md §5)."""

from .primitive import DMPPlusPlus
from .tolerances import PAPER_TOLERANCES, SIMULATION_TOLERANCES, Tolerances

__all__ = ["PAPER_TOLERANCES", "SIMULATION_TOLERANCES", "DMPPlusPlus", "Tolerances"]
