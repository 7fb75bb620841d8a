"""Task allocators for mrta: the thesis's scripted protocols and the project's own, each a
plug-in behind one interface, a registry by name, and :func:`rollout`.

>>> import mrta_env, policies
>>> allocator = policies.make_allocator("greedy")  # or a variant: "greedy[retire=when_useless]"
>>> env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t12_w00"))
>>> metrics = policies.rollout(env, allocator, seed=0)  # doctest: +SKIP

Each allocator is one package (:mod:`policies.spatial_queue` (Algorithm 1),
:mod:`policies.greedy` (Algorithm 2), :mod:`policies.auction` (Algorithm 3),
:mod:`policies.hungarian` (offline schedules, 4.2.1), :mod:`policies.hungarian_online`,
:mod:`policies.random_claims` (``random``), :mod:`policies.lookahead`,
:mod:`policies.learned`) whose ``SPEC`` (:class:`~policies.spec.AllocatorSpec`) declares its
ideal allocator, its robot protocol for the distributed mode, its message kinds, retire rule,
variants and style; :mod:`policies.registry` collects them. Names may be variants
``NAME[key=value,...]`` (:mod:`policies.variants`). :func:`rollout` runs an episode with the
allocator's rules whatever env it is given; :func:`make_env` builds the env the allocators
need (no observation vectors: they read the masks and the board view). Shared building
blocks are in :mod:`policies.common`.

May import :mod:`mrta_env` (its public API, the board view and the observation features),
numpy and scipy; never :mod:`baselines` or :mod:`train`. torch only inside
:mod:`policies.learned`, when a model is loaded.
"""

from __future__ import annotations

from .auction import AuctionAllocator
from .common.protocol import RobotAct, RobotProtocol, RobotView
from .common.snapshot import Snapshot, SnapshotAllocator
from .common.team import DistributedTeam
from .greedy import GreedyAllocator
from .hungarian import HungarianAllocator
from .hungarian_online import HungarianOnlineAllocator
from .interface import Allocator, Broadcast, Decision, HasRules, TeamSpec
from .learned import TRAIN_INSTALL_HINT
from .lookahead import LookaheadAllocator
from .random_claims import RandomAllocator
from .registry import (
    ALLOCATORS,
    GRID,
    PLUGINS,
    THESIS,
    VARIANTS,
    allocator_stats,
    as_distributed,
    canonical_name,
    check_name,
    make_allocator,
    make_env,
    register,
    reset_options,
    spec,
    spec_of,
    specs,
    style,
    unregister,
)
from .rollout import (
    RuleWarning,
    UnsupportedScenarioError,
    apply_decision,
    check_env,
    check_scenario,
    rollout,
)
from .spatial_queue import SpatialQueueAllocator
from .spec import AllocatorSpec, Style

__all__ = [
    "ALLOCATORS", "GRID", "PLUGINS", "THESIS", "TRAIN_INSTALL_HINT", "VARIANTS", "Allocator",
    "AllocatorSpec", "AuctionAllocator", "Broadcast", "Decision", "DistributedTeam",
    "GreedyAllocator", "HasRules", "HungarianAllocator", "HungarianOnlineAllocator",
    "LookaheadAllocator", "RandomAllocator", "RobotAct", "RobotProtocol", "RobotView",
    "RuleWarning", "Snapshot", "SnapshotAllocator", "SpatialQueueAllocator", "Style",
    "UnsupportedScenarioError", "check_scenario",
    "TeamSpec", "allocator_stats", "apply_decision", "as_distributed", "canonical_name",
    "check_env", "check_name", "make_allocator", "make_env", "register", "reset_options",
    "rollout", "spec", "spec_of", "specs", "style", "unregister",
]
