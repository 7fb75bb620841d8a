"""Offline Hungarian schedules (thesis 4.2.1): the plug-in. The planning
(:mod:`policies.hungarian.schedule`), :class:`HungarianAllocator` (ideal mode: schedules
executed rigidly, :mod:`policies.hungarian.allocator`) and :class:`ScheduleRobot` (the
master's broadcast schedules in the distributed mode, :mod:`policies.hungarian.robot`)."""

from ..common.messages import BID, PLAN
from ..spec import AllocatorSpec, Style
from .allocator import HungarianAllocator
from .robot import ScheduleRobot, schedule_robot
from .schedule import Schedule, Visit, plan_schedule

__all__ = ["SPEC", "HungarianAllocator", "Schedule", "ScheduleRobot", "Visit",
           "plan_schedule"]

SPEC = AllocatorSpec(
    name="hungarian", kind="thesis", summary="4.2.1: offline Hungarian schedules (H)",
    build=HungarianAllocator, robot=schedule_robot, messages=(BID, PLAN),
    retire="when_useless", in_grid=True,
    style=Style("H", "Hungarian, offline", "#CC79A7", "X"),
    handles=frozenset({"priorities", "deadlines", "speeds", "sensors", "discovery"}),
)
