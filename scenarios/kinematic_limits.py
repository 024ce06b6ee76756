"""Fig. 6: 1-DoF, two via-points, kinematic limits (paper Sec. 4.4; docs/method-scenarios.md §4).

Demo ``demo_data3`` (T_d = 5 s), ``y_0 = y_d0``, ``g = g_d + 0.3``,
``T_f = 5 s``, ``dt = 2 ms``.  Via-points (s = 0.4, 0.5) and (s = 0.8, 0.5)
with explicit phases are given at t = 0; the MPC variants activate each one
1 s ahead of its phase (``s_v - 1/T_f ≤ s ≤ s_v``).  Soft limits position
[-0.1, 0.7], velocity [-0.5, 0.5], acceleration [-0.8, 0.8]; slack bounds
(0.02, 0.05, 0.2), i.e. hard limits [-0.12, 0.72], [-0.55, 0.55], [-1, 1].

Only variants declaring ``"kinematic_limits"`` (``mpc_dmp_pp``,
``mpc_classical``) run it; the limits reach them through ``variant_params``
and reach metrics and figures through ``extras["limits"]``.
"""

from __future__ import annotations

from ..variants.interface import StoppingRule
from . import demos
from .paper import PAPER, SUITE_TAG
from .scenario import Event, Scenario, register

DEMO = "demo_data3"
GOAL_OFFSET = 0.3
DT = 0.002
VIA_POINTS = ((0.4, 0.5), (0.8, 0.5))
LIMITS = {
    "position": (-0.1, 0.7),
    "velocity": (-0.5, 0.5),
    "acceleration": (-0.8, 0.8),
    "slack": (0.02, 0.05, 0.2),
}
MPC_VARIANTS = ("mpc_dmp_pp", "mpc_classical")


def kinematic_limits_scenario(name: str = "kinematic_limits") -> Scenario:
    """Build the Fig. 6 scenario (see the module docstring)."""
    demo = demos.load(DEMO)
    goal = (float(demo.goal[0]) + GOAL_OFFSET,)
    return Scenario(
        name=name,
        demo=DEMO,
        goal=goal,
        dt=DT,
        events=(
            Event(
                0.0,
                "via_points",
                group="via",
                points=tuple((y,) for _, y in VIA_POINTS),
                phases=tuple(s for s, _ in VIA_POINTS),
            ),
        ),
        stopping=StoppingRule(extra_time=0.0),
        variant_params={v: {"limits": LIMITS} for v in MPC_VARIANTS},
        requires=frozenset({"kinematic_limits"}),
        description="1-DoF, via-points at s = 0.4 and 0.8, soft/hard kinematic limits via MPC",
        figure="Fig. 6",
        extras={
            SUITE_TAG: (PAPER,),
            "order": 60,
            "figure_panel": "6",
            "limits": LIMITS,
            "via_points": VIA_POINTS,
        },
    )


register(kinematic_limits_scenario())
