"""The distributed planner: every robot plans the team's remaining episode with lookahead's
planner (:mod:`policies.lookahead`) on its own belief and announces the claim its plan
starts with as a bid (the nearest announcer keeps a task, as in greedy's chain): the
plug-in. :class:`DistributedPlanner` (:mod:`policies.dplan.allocator`: in the ideal mode it
is lookahead itself) and :class:`PlannerRobot` (one robot in the distributed mode,
:mod:`policies.dplan.robot`). A package of its own rather than a robot protocol inside
``lookahead``: its options (each robot's planning budget, the timing of its claims) and its
label are its own, and lookahead's files stay as they are."""

from ..common.messages import BID
from ..spec import AllocatorSpec, Style
from .allocator import DistributedPlanner
from .messages import INSPECTED, TEAMPLAN
from .robot import PlannerRobot, dplan_robot

__all__ = ["INSPECTED", "SPEC", "TEAMPLAN", "DistributedPlanner", "PlannerRobot"]

SPEC = AllocatorSpec(
    name="dplan", kind="planner",
    summary="each robot plans with lookahead on its own belief and bids its next claim",
    build=DistributedPlanner, robot=dplan_robot, messages=(BID, TEAMPLAN, INSPECTED),
    retire="when_useless",
    style=Style("DP", "distributed look-ahead planner", "#56B4E9", "h"),  # lookahead's hue
)
