"""Gait timing (which sample belongs to which support), reference steps, and per-tick schedules."""

from walkopt.gait.planner import ReferenceSteps, plan_reference_steps
from walkopt.gait.timing import GaitTiming, Support

__all__ = ["GaitTiming", "ReferenceSteps", "Support", "plan_reference_steps"]
