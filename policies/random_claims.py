"""Random valid claims: the sanity floor. At every decision point each free robot claims a
task drawn at random among those it may claim, no two robots the same task (a random maximal
matching of the eligible pairs, seeded by ``reset(seed)``).

Messages per decision: one ACCEPT per claim, one PERFORMED per inspection (the occupancy
signals any team needs); no bids.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .interface import Decision, TeamSpec
from .matching import greedy_matching
from .snapshot import Snapshot, SnapshotAllocator

if TYPE_CHECKING:
    from .distributed.protocol import RobotProtocol

__all__ = ["RandomAllocator", "random_assign"]


def random_assign(eligible: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random maximal matching of the ``eligible`` (m, n) pairs: (m,) task index or -1.
    Robot and task positions play no part."""
    eligible = np.asarray(eligible, dtype=bool)
    keys = rng.random(eligible.shape)
    return greedy_matching(keys, eligible).assignment


class RandomAllocator(SnapshotAllocator):
    """Uniformly random valid claims."""

    name = "random"

    def _decide(self, snap: Snapshot) -> Decision:
        return snap.decision(random_assign(snap.eligible, self.rng))

    def robot_protocol(self, index: int, team: TeamSpec, rng: np.random.Generator
                       ) -> RobotProtocol:
        """Distributed mode: each robot claims a random task it may claim, alone."""
        from .distributed.independent import IndependentRobot, random_choice

        return IndependentRobot(index, len(team.agents), rng, random_choice)
