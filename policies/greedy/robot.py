"""The distributed greedy robot (Algorithm 2 over the radio): bidding rounds of
:mod:`policies.common.rounds`, each robot bidding the distance to its nearest open task."""

from __future__ import annotations

import numpy as np

from ..common.matching import distances
from ..common.protocol import RobotView
from ..common.rounds import BidRounds
from ..interface import TeamSpec

__all__ = ["GreedyRobot", "greedy_robot"]


class GreedyRobot(BidRounds):
    """Algorithm 2: bid the distance (m) to the closest available task; lowest first."""

    def values(self, view: RobotView) -> np.ndarray:
        return distances(view.xy, view.board.task_xy)[0]


def greedy_robot(allocator: object, index: int, team: TeamSpec, rng: np.random.Generator
                 ) -> GreedyRobot:
    """Robot ``index``'s protocol (the spec's robot factory)."""
    return GreedyRobot(index, len(team.agents), rng)
