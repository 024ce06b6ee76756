"""A minimum-jerk straight-line baseline, packaged as a dmpbench plug-in."""

from dmpbench_linear.variant import LinearInterpolation

__all__ = ["LinearInterpolation"]
