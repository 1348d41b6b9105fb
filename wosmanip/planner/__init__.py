"""Planning on the WoS navigation potential: gradient ascent, and guided ascent along a
certified ball-tree guide for goals behind obstacles."""

from .ball_tree import TreeResult, TreeSettings, grow_trees
from .gradient_ascent import plan, planning_radius
from .guided import plan_guided
from .result import FIELD_DOCS, PlanMethod, PlanResult, PlanStatus
from .settings import STRATEGIES, PlannerSettings

__all__ = [
    "FIELD_DOCS",
    "STRATEGIES",
    "PlanMethod",
    "PlanResult",
    "PlanStatus",
    "PlannerSettings",
    "TreeResult",
    "TreeSettings",
    "grow_trees",
    "plan",
    "plan_guided",
    "planning_radius",
]
