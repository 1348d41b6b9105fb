"""Gradient-ascent planning on the WoS navigation potential."""

from .gradient_ascent import plan, planning_radius
from .result import FIELD_DOCS, PlanResult, PlanStatus
from .settings import PlannerSettings

__all__ = ["FIELD_DOCS", "PlanResult", "PlanStatus", "PlannerSettings", "plan", "planning_radius"]
