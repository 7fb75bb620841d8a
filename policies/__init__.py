"""Task allocators for mrta: the thesis's scripted protocols behind one interface, a registry
by name, and :func:`rollout`.

>>> import mrta_env, policies
>>> env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t12_w00"))
>>> metrics = policies.rollout(env, policies.make_allocator("spatial_queue"), seed=0)
... # doctest: +SKIP

Names (see :mod:`policies.registry`): ``spatial_queue`` (Algorithm 1), ``greedy``
(Algorithm 2), ``auction`` (Algorithm 3), ``hungarian`` (offline schedules, 4.2.1),
``hungarian_online``, ``random`` and ``learned`` (imported from :mod:`policies.learned` on
demand).

May import :mod:`mrta_env` (its public API, the board view and the observation features),
numpy and scipy; never :mod:`baselines` or :mod:`train`. torch only inside
:mod:`policies.learned`, when a model is loaded.
"""

from __future__ import annotations

from .auction import AuctionAllocator
from .greedy import GreedyAllocator
from .hungarian import HungarianAllocator
from .hungarian_online import HungarianOnlineAllocator
from .interface import Allocator, Decision, Message, TeamSpec
from .random_claims import RandomAllocator
from .registry import ALLOCATORS, GRID, SCRIPTED, THESIS, TRAIN_INSTALL_HINT, make_allocator
from .rollout import apply_decision, rollout
from .snapshot import Snapshot, SnapshotAllocator
from .spatial_queue import SpatialQueueAllocator

__all__ = [
    "ALLOCATORS", "GRID", "SCRIPTED", "THESIS", "TRAIN_INSTALL_HINT", "Allocator",
    "AuctionAllocator", "Decision", "GreedyAllocator", "HungarianAllocator",
    "HungarianOnlineAllocator", "Message", "RandomAllocator", "SnapshotAllocator", "Snapshot",
    "SpatialQueueAllocator", "TeamSpec", "apply_decision", "make_allocator", "rollout",
]
