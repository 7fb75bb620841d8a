"""Look-ahead allocation: plan the remaining episode in the kinematic model at every
decision, carry out its first claims (the project's own planner; not in the thesis): the
plug-in. :class:`LookaheadAllocator` (:mod:`policies.lookahead.allocator`), the planning
model (:mod:`policies.lookahead.plan`), the fast constructions for large boards
(:mod:`policies.lookahead.build`), plan repair (:mod:`policies.lookahead.repair`), the
simulated annealing (:mod:`policies.lookahead.anneal`) and its incremental evaluation
(:mod:`policies.lookahead.incremental`). It runs with ``coordination="ideal"`` only."""

from ..spec import AllocatorSpec, Style
from .allocator import LookaheadAllocator

__all__ = ["SPEC", "LookaheadAllocator"]

SPEC = AllocatorSpec(
    name="lookahead", kind="planner",
    summary="plans the rest of the episode in the kinematic model at every decision",
    build=LookaheadAllocator, robot=None, retire="when_useless",
    handles=frozenset({"priorities", "deadlines", "speeds"}),
    style=Style("lookahead", "look-ahead planner", "#56B4E9", "v"),
)
