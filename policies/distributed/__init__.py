"""The allocators' protocols for ``coordination="distributed"``: every robot runs its own
instance, with its own state, and decides from its own belief and the messages it received
(see each module's docstring for the protocol, message by message).

| allocator | protocol |
|-----------|----------|
| ``greedy``, ``spatial_queue``, ``auction`` | bidding rounds (``rounds``) |
| ``hungarian_online`` | leader-computed assignments (``plans``) |
| ``hungarian`` | broadcast schedules from the master (``plans``) |
| ``random``, ``learned`` | each robot picks alone (``independent``) |
"""

from .independent import IndependentRobot
from .plans import OnlineHungarianRobot, ScheduleRobot
from .protocol import RobotAct, RobotProtocol, RobotView
from .rounds import AuctionRobot, BidRounds, GreedyRobot, SpatialQueueRobot
from .team import DistributedTeam, as_distributed

__all__ = ["AuctionRobot", "BidRounds", "DistributedTeam", "GreedyRobot", "IndependentRobot",
           "OnlineHungarianRobot", "RobotAct", "RobotProtocol", "RobotView", "ScheduleRobot",
           "SpatialQueueRobot", "as_distributed"]
