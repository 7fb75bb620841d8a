"""Random valid claims, the sanity floor: the plug-in (registry name ``random``)."""

from ..spec import AllocatorSpec, Style
from .allocator import RandomAllocator, random_assign
from .robot import random_choice, random_robot

__all__ = ["SPEC", "RandomAllocator", "random_assign", "random_choice"]

SPEC = AllocatorSpec(
    name="random", kind="sanity", summary="random valid claims",
    build=RandomAllocator, robot=random_robot, retire="when_useless",
    style=Style("random", "random claims", "#464646", "P"),
    handles=frozenset({"priorities", "deadlines", "speeds", "sensors", "discovery"}),
)
