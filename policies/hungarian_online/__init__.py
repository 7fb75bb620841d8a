"""Online Hungarian allocation (the Hungarian method re-solved at every decision; a reference,
not in the thesis): the plug-in. :class:`HungarianOnlineAllocator` (ideal mode) and
:class:`OnlineHungarianRobot` (leader-computed assignments in the distributed mode)."""

from ..common.messages import BID, PLAN
from ..spec import AllocatorSpec, Style
from .allocator import HungarianOnlineAllocator, hungarian_online_assign
from .robot import OnlineHungarianRobot, online_hungarian_robot

__all__ = ["SPEC", "HungarianOnlineAllocator", "OnlineHungarianRobot",
           "hungarian_online_assign"]

SPEC = AllocatorSpec(
    name="hungarian_online", kind="reference",
    summary="the Hungarian method re-solved at every decision",
    build=HungarianOnlineAllocator, robot=online_hungarian_robot, messages=(BID, PLAN),
    retire="when_useless", in_grid=True,
    style=Style("H-online", "Hungarian, online", "#E69F00", "o"),
    handles=frozenset({"priorities", "deadlines", "speeds", "sensors", "discovery"}),
)
