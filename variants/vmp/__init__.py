"""VMP (Zhou et al. 2019), as the DMP++ paper adapts it (docs/method.md §6)."""

from .primitive import VMP

__all__ = ["VMP"]
