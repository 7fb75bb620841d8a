"""The distributed spatial-queue robot (Algorithm 1 over the radio): bidding rounds of
:mod:`policies.common.rounds`, each robot bidding the head of its queue, scored over its own
believed board."""

from __future__ import annotations

import numpy as np

from ..common.matching import MIN_DISTANCE, distances
from ..common.protocol import RobotView
from ..common.rounds import BidRounds
from ..interface import TeamSpec
from .allocator import TIE_BREAK, SpatialQueueAllocator, task_scores

__all__ = ["SpatialQueueRobot", "spatial_queue_robot"]


class SpatialQueueRobot(BidRounds):
    """Algorithm 1: bid the head of the queue, scores ``V M + V`` (1/m) of equation 3.2
    over this robot's believed board (``matrix``: ``"incomplete"`` all believed-incomplete
    tasks, or ``"own"`` those not inspected by it); highest first."""

    maximize = True

    def __init__(self, index: int, m: int, rng: np.random.Generator,
                 min_distance: float = MIN_DISTANCE, matrix: str = "incomplete") -> None:
        super().__init__(index, m, rng)
        self.min_distance = min_distance
        self.matrix = matrix

    def values(self, view: RobotView) -> np.ndarray:
        b = view.board
        in_matrix = b.on_board.copy()
        if self.matrix == "own":
            in_matrix &= ~b.inspected[self.index]
        scores = task_scores(view.xy, b.task_xy, in_matrix, self.min_distance)
        near = 1.0 / np.maximum(distances(view.xy, b.task_xy)[0], self.min_distance)
        return scores + TIE_BREAK * near


def spatial_queue_robot(allocator: SpatialQueueAllocator, index: int, team: TeamSpec,
                        rng: np.random.Generator) -> SpatialQueueRobot:
    """Robot ``index``'s protocol, with the allocator's ``min_distance`` and ``matrix``."""
    return SpatialQueueRobot(index, len(team.agents), rng, allocator.min_distance,
                             allocator.matrix)
