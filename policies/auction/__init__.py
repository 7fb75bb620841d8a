"""Repeated auctions (thesis 4.2.3, Algorithm 3, after Luo 2012): the plug-in.

:class:`AuctionAllocator` (ideal mode, :mod:`policies.auction.allocator`) and
:class:`AuctionRobot` (one robot in the distributed mode, :mod:`policies.auction.robot`).
"""

from ..common.messages import BID
from ..spec import AllocatorSpec, Style
from .allocator import EPSILON, AuctionAllocator, AuctionResult, auction_assign, run_auction
from .robot import AuctionRobot, auction_robot

__all__ = ["EPSILON", "SPEC", "AuctionAllocator", "AuctionResult", "AuctionRobot",
           "auction_assign", "run_auction"]

SPEC = AllocatorSpec(
    name="auction", kind="thesis", summary="Algorithm 3: repeated auctions after Luo 2012 (RA)",
    build=AuctionAllocator, robot=auction_robot, messages=(BID,), retire="at_end",
    variants=("auction[retire=when_useless]",), in_grid=True,
    style=Style("RA", "repeated auctions", "#D55E00", "s"),
    handles=frozenset({"priorities", "deadlines", "speeds", "sensors", "discovery"}),
)
