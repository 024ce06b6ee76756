"""Cells that together reach every compiled path of the built-in variants.

Goal moves, via-point groups added and moved, the kinematic-limits MPC and the pose
variants: the interpreted-reference test runs each with the JIT disabled, and the
registry test checks that none calls an entry point with types outside its signatures.
"""

from __future__ import annotations

#: ``(scenario, variants)``.
CELLS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("dynamic_via_points", ("dmp_pp", "vmp")),
    ("displaced_target_a", ("dmp", "dmp_rot", "dmp_bio_plus", "dmp_pp", "vmp")),
    ("close_endpoints", ("dmp_pp",)),
    ("kinematic_limits", ("mpc_classical", "mpc_dmp_pp")),
    ("pose_box_displaced", ("dmp_pose", "dmp_pp_pose")),
    ("pose_packing_obstacle", ("dmp_pp_pose",)),
)

#: The cells one by one, as ``(scenario, variant)``.
PAIRS: list[tuple[str, str]] = [(scenario, name) for scenario, names in CELLS for name in names]
