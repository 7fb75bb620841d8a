"""Building the world of a config's motion model, from the one registry of motion models
(:data:`mrta_env.config.MOTION_MODELS`: names and the import paths of their world classes,
kept in the config layer so that every layer can read it).

A motion model is a subclass of :class:`~mrta_env.sim.core.World` that implements its motion
model interface (declared there, typed); :func:`mrta_env.config.register_motion_model` makes
it available to the config, the evaluation's ``motion`` axis, the command line and the
benchmarks. ``docs/adding-a-motion-model.md`` walks through adding one.
"""

from __future__ import annotations

import importlib

from ..config import EnvConfig
from ..config.motion import MOTION_MODELS
from .core import World

__all__ = ["make_world", "world_class"]


def world_class(name: str) -> type[World]:
    """The world class of registered motion model ``name``; ValueError naming the entry when
    its target cannot be imported or is not a :class:`World`."""
    entry = MOTION_MODELS.get(name)
    if entry is None:
        raise ValueError(f"unknown motion model {name!r}; known: {', '.join(MOTION_MODELS)}")
    module, _, attr = entry.target.partition(":")
    try:
        found = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"motion model {name}: cannot load {entry.target} ({exc})") from None
    if not (isinstance(found, type) and issubclass(found, World)):
        raise ValueError(f"motion model {name}: {entry.target} is not a subclass of "
                         "mrta_env.sim.core.World")
    return found


def make_world(cfg: EnvConfig) -> World:
    """The world of ``cfg.motion``."""
    return world_class(cfg.motion)(cfg)
