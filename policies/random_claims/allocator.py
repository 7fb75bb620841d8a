"""Random valid claims: the sanity floor. At every decision point each free robot claims a
task drawn at random among those it may claim, no two robots the same task (a random maximal
matching of the eligible pairs, seeded by ``reset(seed)``).

Messages per decision: one ACCEPT per claim, one PERFORMED per inspection (the occupancy
signals any team needs); no bids.
"""

from __future__ import annotations

import numpy as np

from ..common.matching import greedy_matching
from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision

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
