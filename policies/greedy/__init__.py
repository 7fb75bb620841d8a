"""Decentralized greedy allocation (thesis 4.2.2, Algorithm 2): the plug-in.

:class:`GreedyAllocator` (ideal mode, :mod:`policies.greedy.allocator`) and
:class:`GreedyRobot` (one robot in the distributed mode, :mod:`policies.greedy.robot`).
"""

from ..common.messages import BID
from ..spec import AllocatorSpec, Style
from .allocator import GreedyAllocator, greedy_assign
from .robot import GreedyRobot, greedy_robot

__all__ = ["SPEC", "GreedyAllocator", "GreedyRobot", "greedy_assign"]

SPEC = AllocatorSpec(
    name="greedy", kind="thesis", summary="Algorithm 2: decentralized greedy (DG)",
    build=GreedyAllocator, robot=greedy_robot, messages=(BID,), retire="at_end",
    variants=("greedy[retire=when_useless]",), in_grid=True,
    style=Style("DG", "decentralized greedy", "#0072B2", "D"),
    handles=frozenset({"priorities", "deadlines", "speeds", "sensors", "discovery"}),
)
