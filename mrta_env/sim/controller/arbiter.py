"""Subsumption arbitration: the highest-priority active layer drives each robot."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from .perception import Perception, Proposal

STOP = "stop"  # the name of "no layer": the robot stands still


class Layer(Protocol):
    """A subsumption layer: a name and one method."""

    name: str

    def propose(self, p: Perception) -> Proposal: ...


class Subsumption:
    """Combines the proposals of ``layers``, given from the lowest to the highest priority.

    ``names`` is ``("stop", <layer names in priority order>)``: the index :meth:`combine`
    returns for each robot.
    """

    def __init__(self, layers: Sequence[Layer]) -> None:
        names = [layer.name for layer in layers]
        if len(set(names)) != len(names) or STOP in names:
            raise ValueError(f"layer names must be distinct and not {STOP!r}, got {names}")
        self.layers = tuple(layers)
        self.names: tuple[str, ...] = (STOP, *names)

    def combine(self, proposals: Sequence[Proposal]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(v, w, layer) per robot from one proposal per layer (in ``layers`` order);
        ``layer`` indexes :attr:`names` (0: no layer drove it, it stops)."""
        if len(proposals) != len(self.layers):
            raise ValueError(f"expected {len(self.layers)} proposals, got {len(proposals)}")
        m = len(proposals[0].v)
        v, w = np.zeros(m), np.zeros(m)
        layer = np.zeros(m, dtype=np.int64)
        for rank, p in enumerate(proposals, start=1):
            if not p.active.any():
                continue
            v = np.where(p.active, p.v, v)
            w = np.where(p.active, p.w, w)
            layer = np.where(p.active, rank, layer)
        return v, w, layer
