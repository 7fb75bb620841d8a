"""Task allocators for mrta: the thesis's scripted protocols and a registry by name.

>>> import mrta_env, policies
>>> env = mrta_env.parallel_env(num_robots=5, task_file="baselines/worlds/t12_w00.csv")
>>> metrics = policies.rollout(env, policies.make_allocator("spatial_queue"), seed=0)
... # doctest: +SKIP

Names: ``spatial_queue`` (Algorithm 1), ``greedy`` (Algorithm 2), ``auction`` (Algorithm 3),
``hungarian`` (offline schedules, 4.2.1), ``hungarian_online``, ``random`` and ``learned``
(imported from :mod:`policies.learned` on demand).
"""

from __future__ import annotations

import importlib
from typing import Any

from .auction import AuctionAllocator
from .base import Allocator, Decision, Message, TeamSpec
from .greedy import GreedyAllocator
from .hungarian import HungarianAllocator
from .hungarian_online import HungarianOnlineAllocator
from .random_claims import RandomAllocator
from .rollout import apply_decision, rollout
from .spatial_queue import SpatialQueueAllocator

SCRIPTED: dict[str, type[Allocator]] = {
    "spatial_queue": SpatialQueueAllocator,
    "greedy": GreedyAllocator,
    "auction": AuctionAllocator,
    "hungarian": HungarianAllocator,
    "hungarian_online": HungarianOnlineAllocator,
    "random": RandomAllocator,
}
ALLOCATORS: tuple[str, ...] = (*SCRIPTED, "learned")


def make_allocator(name: str, **kwargs: Any) -> Any:
    """A new allocator by registry name; ``kwargs`` go to its constructor.

    ``learned`` is imported from :mod:`policies.learned` (its ``make_allocator(**kwargs)``,
    or else its ``LearnedAllocator`` class) only when asked for.
    """
    if name in SCRIPTED:
        return SCRIPTED[name](**kwargs)
    if name == "learned":
        try:
            module = importlib.import_module(".learned", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.learned":
                raise
            raise ImportError("the 'learned' allocator lives in policies/learned.py, which "
                              "does not exist yet (it is written with the training code, "
                              "see train/)") from None
        factory = getattr(module, "make_allocator", None) or module.LearnedAllocator
        return factory(**kwargs)
    raise ValueError(f"unknown allocator {name!r}; known: {', '.join(ALLOCATORS)}")


__all__ = [
    "ALLOCATORS", "Allocator", "AuctionAllocator", "Decision", "GreedyAllocator",
    "HungarianAllocator", "HungarianOnlineAllocator", "Message", "RandomAllocator",
    "SpatialQueueAllocator", "TeamSpec", "apply_decision", "make_allocator", "rollout",
]
