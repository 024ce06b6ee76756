"""Metrics computed from executed trajectories."""
