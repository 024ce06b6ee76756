"""Scenarios: declarative generalization tasks that drive the variants."""
