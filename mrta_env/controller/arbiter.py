"""Subsumption arbitration: the highest-priority active layer drives each robot."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import Proposal

LAYER_NAMES = ("stop", "goal", "avoid", "predict", "bump")


class Subsumption:
    """Combine proposals ordered from lowest to highest priority (goal, avoid, predict,
    bump)."""

    def combine(self, proposals: Sequence[Proposal]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(left, right, layer) per robot; ``layer`` indexes ``LAYER_NAMES`` (0: no layer,
        the robot stops)."""
        m = len(proposals[0].left)
        left, right = np.zeros(m), np.zeros(m)
        layer = np.zeros(m, dtype=np.int64)
        for rank, p in enumerate(proposals, start=1):
            if not p.active.any():
                continue
            left = np.where(p.active, p.left, left)
            right = np.where(p.active, p.right, right)
            layer = np.where(p.active, rank, layer)
        return left, right, layer
