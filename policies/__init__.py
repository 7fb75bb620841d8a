"""Task allocators for mrta: the thesis's scripted protocols behind one interface, a registry
by name, and :func:`rollout`.

>>> import mrta_env, policies
>>> allocator = policies.make_allocator("greedy")  # or a variant: "greedy[retire=when_useless]"
>>> env = policies.make_env(allocator, num_robots=5, task_file=mrta_env.worlds.path("t12_w00"))
>>> metrics = policies.rollout(env, allocator, seed=0)  # doctest: +SKIP

Names (see :mod:`policies.registry`): ``spatial_queue`` (Algorithm 1), ``greedy``
(Algorithm 2), ``auction`` (Algorithm 3), ``hungarian`` (offline schedules, 4.2.1),
``hungarian_online``, ``random`` and ``learned`` (imported from :mod:`policies.learned` on
demand), and variants ``NAME[key=value,...]`` (:mod:`policies.variants`).
:func:`make_env` builds the env with what the allocator's rules need (``auto_retire``).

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
from .registry import (
    ALLOCATORS,
    GRID,
    SCRIPTED,
    THESIS,
    TRAIN_INSTALL_HINT,
    VARIANTS,
    allocator_stats,
    canonical_name,
    check_name,
    env_options,
    make_allocator,
    make_env,
)
from .rollout import RuleWarning, apply_decision, check_env, rollout
from .snapshot import Snapshot, SnapshotAllocator
from .spatial_queue import SpatialQueueAllocator

__all__ = [
    "ALLOCATORS", "GRID", "SCRIPTED", "THESIS", "TRAIN_INSTALL_HINT", "VARIANTS", "Allocator",
    "AuctionAllocator", "Decision", "GreedyAllocator", "HungarianAllocator",
    "HungarianOnlineAllocator", "Message", "RandomAllocator", "RuleWarning",
    "SnapshotAllocator", "Snapshot", "SpatialQueueAllocator", "TeamSpec", "allocator_stats",
    "apply_decision", "canonical_name", "check_env", "check_name", "env_options",
    "make_allocator", "make_env", "rollout",
]
