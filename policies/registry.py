"""The one list of allocators, by name, and :func:`make_allocator`.

| name | kind | what |
|------|------|------|
| ``spatial_queue`` | thesis | Algorithm 1: transition-matrix look-ahead (TM) |
| ``greedy`` | thesis | Algorithm 2: decentralized greedy (DG) |
| ``auction`` | thesis | Algorithm 3: repeated auctions after Luo 2012 (RA) |
| ``hungarian`` | thesis | 4.2.1: offline Hungarian schedules (H) |
| ``hungarian_online`` | reference | the Hungarian method re-solved at every decision |
| ``random`` | sanity | random valid claims |
| ``learned`` | learned | a trained MaskablePPO policy (needs the ``train`` extra) |

:data:`THESIS` are the thesis's four, :data:`GRID` the allocators of the evaluation grids
(the four and the online Hungarian), :data:`SCRIPTED` every scripted class by name.
"""

from __future__ import annotations

import importlib
from typing import Any

from .auction import AuctionAllocator
from .greedy import GreedyAllocator
from .hungarian import HungarianAllocator
from .hungarian_online import HungarianOnlineAllocator
from .interface import Allocator
from .random_claims import RandomAllocator
from .snapshot import SnapshotAllocator
from .spatial_queue import SpatialQueueAllocator

__all__ = ["ALLOCATORS", "GRID", "SCRIPTED", "THESIS", "TRAIN_INSTALL_HINT", "make_allocator"]

SCRIPTED: dict[str, type[SnapshotAllocator]] = {
    "spatial_queue": SpatialQueueAllocator,
    "greedy": GreedyAllocator,
    "auction": AuctionAllocator,
    "hungarian": HungarianAllocator,
    "hungarian_online": HungarianOnlineAllocator,
    "random": RandomAllocator,
}
THESIS: tuple[str, ...] = ("spatial_queue", "greedy", "auction", "hungarian")
GRID: tuple[str, ...] = (*THESIS, "hungarian_online")
ALLOCATORS: tuple[str, ...] = (*SCRIPTED, "learned")

TRAIN_INSTALL_HINT = ("the learned allocator and mrta train need torch and stable-baselines3 "
                      "with sb3-contrib: first pip install torch==2.13.0 (the CPU build; "
                      "other routes pull a multi-GB CUDA build), then, from the clone, "
                      "pip install -e '.[train]'")


def make_allocator(name: str, **kwargs: Any) -> Allocator:
    """A new allocator by registry name; ``kwargs`` go to its constructor.

    ``learned`` is imported from :mod:`policies.learned` (its ``make_allocator(**kwargs)``)
    only when asked for; torch is imported only when its model is loaded.
    """
    if name in SCRIPTED:
        return SCRIPTED[name](**kwargs)
    if name == "learned":
        module = importlib.import_module("policies.learned")
        return module.make_allocator(**kwargs)
    raise ValueError(f"unknown allocator {name!r}; known: {', '.join(ALLOCATORS)}")
