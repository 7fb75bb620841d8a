"""The one list of allocators, by name, and :func:`make_allocator`.

| name | kind | what |
|------|------|------|
| ``spatial_queue`` | thesis | Algorithm 1: transition-matrix look-ahead (TM) |
| ``greedy`` | thesis | Algorithm 2: decentralized greedy (DG) |
| ``auction`` | thesis | Algorithm 3: repeated auctions after Luo 2012 (RA) |
| ``hungarian`` | thesis | 4.2.1: offline Hungarian schedules (H) |
| ``hungarian_online`` | reference | the Hungarian method re-solved at every decision |
| ``random`` | sanity | random valid claims |
| ``lookahead`` | planner | plans the rest of the episode in the kinematic model at every decision |
| ``learned`` | learned | a trained MaskablePPO policy (needs the ``train`` extra) |

:data:`THESIS` are the thesis's four, :data:`GRID` the allocators of the evaluation grids
(the four and the online Hungarian), :data:`SCRIPTED` every scripted class by name, and
:data:`VARIANTS` the other readings of the thesis's text that the thesis grid runs beside
them (the defaults follow the text; see each module's docstring):

| variant | label | what changes |
|---------|-------|--------------|
| ``spatial_queue[matrix=own]`` | TM(own) | each robot's matrix leaves out the tasks it inspected |
| ``spatial_queue[retire=at_end]`` | TM(at_end) | robots run until all work is done |
| ``greedy[retire=when_useless]`` | DG(when_useless) | a robot stops when it can do nothing more |
| ``auction[retire=when_useless]`` | RA(when_useless) | a robot stops when it can do nothing more |

A name ``NAME[key=value,...]`` is a variant (:mod:`policies.variants`): its options go to the
constructor. :func:`canonical_name` gives one name per configuration.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Mapping
from typing import Any

from .auction import AuctionAllocator
from .greedy import GreedyAllocator
from .hungarian import HungarianAllocator
from .hungarian_online import HungarianOnlineAllocator
from .interface import Allocator
from .lookahead import LookaheadAllocator
from .random_claims import RandomAllocator
from .snapshot import SnapshotAllocator
from .spatial_queue import SpatialQueueAllocator
from .variants import format_name, parse_name

__all__ = ["ALLOCATORS", "GRID", "SCRIPTED", "THESIS", "TRAIN_INSTALL_HINT", "VARIANTS",
           "allocator_stats", "canonical_name", "check_name", "env_options", "make_allocator",
           "make_env"]

SCRIPTED: dict[str, type[SnapshotAllocator]] = {
    "spatial_queue": SpatialQueueAllocator,
    "greedy": GreedyAllocator,
    "auction": AuctionAllocator,
    "hungarian": HungarianAllocator,
    "hungarian_online": HungarianOnlineAllocator,
    "random": RandomAllocator,
    "lookahead": LookaheadAllocator,
}
THESIS: tuple[str, ...] = ("spatial_queue", "greedy", "auction", "hungarian")
GRID: tuple[str, ...] = (*THESIS, "hungarian_online")
ALLOCATORS: tuple[str, ...] = (*SCRIPTED, "learned")
VARIANTS: tuple[str, ...] = ("spatial_queue[matrix=own]", "spatial_queue[retire=at_end]",
                             "greedy[retire=when_useless]", "auction[retire=when_useless]")

TRAIN_INSTALL_HINT = ("the learned allocator and mrta train need torch and stable-baselines3 "
                      "with sb3-contrib: first pip install torch==2.13.0 (the CPU build; "
                      "other routes pull a multi-GB CUDA build), then, from the clone, "
                      "pip install -e '.[train]'")


def _parameters(base: str) -> dict[str, inspect.Parameter] | None:
    """The constructor parameters of a scripted allocator (None for ``learned``)."""
    if base not in SCRIPTED:
        return None
    params = inspect.signature(SCRIPTED[base].__init__).parameters
    return {k: p for k, p in params.items() if k != "self"}


def check_name(name: str) -> tuple[str, dict[str, Any]]:
    """Parse an allocator name (plain or ``NAME[key=value,...]``) and check the registry name
    and the option names; returns ``(registry name, options)``. ValueError for an unknown
    allocator or a malformed name, TypeError for an option the constructor does not take
    (each naming it)."""
    base, options = parse_name(name)
    if base not in ALLOCATORS:
        raise ValueError(f"unknown allocator {base!r}; known: {', '.join(ALLOCATORS)}")
    params = _parameters(base)
    if params is not None:
        unknown = sorted(set(options) - set(params))
        if unknown:
            raise TypeError(f"{base} has no option {', '.join(map(repr, unknown))}; its "
                            f"options: {', '.join(params) or 'none'}")
    return base, options


def canonical_name(name: str) -> str:
    """One name per configuration: options sorted by key, those equal to the constructor's
    defaults dropped (``"spatial_queue[matrix=incomplete]"`` -> ``"spatial_queue"``)."""
    base, options = check_name(name)
    params = _parameters(base) or {}
    kept = {k: v for k, v in options.items()
            if k not in params or params[k].default is inspect.Parameter.empty
            or v != params[k].default}
    if "retire" in kept and base in SCRIPTED and kept["retire"] == \
            SCRIPTED[base].default_retire:
        del kept["retire"]
    return format_name(base, kept)


def make_allocator(name: str, **kwargs: Any) -> Allocator:
    """A new allocator by registry name, plain or a variant ``NAME[key=value,...]``; the
    variant's options and ``kwargs`` go to its constructor (an option in both is an error).

    ``learned`` is imported from :mod:`policies.learned` (its ``make_allocator(**kwargs)``)
    only when asked for; torch is imported only when its model is loaded.
    """
    base, options = check_name(name)
    both = sorted(set(options) & set(kwargs))
    if both:
        raise ValueError(f"option {', '.join(map(repr, both))} given both in the name "
                         f"{name!r} and as an argument")
    options.update(kwargs)
    if base in SCRIPTED:
        return SCRIPTED[base](**options)
    module = importlib.import_module("policies.learned")
    return module.make_allocator(**options)


def env_options(allocator: Any) -> dict[str, Any]:
    """The env config keys ``allocator``'s rules need (its ``env_options()``, if it has one:
    ``{"auto_retire": ...}`` for the scripted ones); empty for a duck-typed allocator."""
    hook = getattr(allocator, "env_options", None)
    return dict(hook()) if callable(hook) else {}


def allocator_stats(allocator: Any) -> dict[str, Any]:
    """``allocator.stats()`` (the episode's decision statistics, plain numbers), if it has
    that hook; empty otherwise."""
    hook = getattr(allocator, "stats", None)
    return dict(hook()) if callable(hook) else {}


def make_env(allocator: Any, render_mode: str | None = None, **config: Any) -> Any:
    """:func:`mrta_env.parallel_env` with the config keys ``allocator`` needs
    (:func:`env_options`) under ``config`` (a key given in ``config`` wins, and
    :func:`policies.rollout` then warns that the allocator's rule is not carried out)."""
    import mrta_env

    merged: Mapping[str, Any] = {**env_options(allocator), **config}
    return mrta_env.parallel_env(render_mode=render_mode, **merged)
