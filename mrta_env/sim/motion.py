"""The motion models, by name: the one registry that the config's ``motion`` key, the
evaluation's ``motion`` axis, the command line and the benchmarks read.

A motion model is a subclass of :class:`~mrta_env.sim.core.World` that implements its
motion model interface (declared there, typed); registering it here under the name that
``EnvConfig.motion`` accepts (:data:`mrta_env.config.MOTIONS`, which must list the same
names: a test checks it) makes it available everywhere. ``docs/adding-a-motion-model.md``
walks through adding one.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import EnvConfig
from .core import World
from .kinematic import KinematicWorld
from .physics import PhysicsWorld

__all__ = ["MOTION_MODELS", "MotionModel", "make_world"]


@dataclass(frozen=True)
class MotionModel:
    """A registered motion model: its ``name`` (the config's ``motion`` value), the
    ``world`` class that implements it and a one-line ``summary`` (for help texts)."""

    name: str
    world: type[World]
    summary: str


MOTION_MODELS: dict[str, MotionModel] = {model.name: model for model in (
    MotionModel("physics", PhysicsWorld,
                "pymunk rigid bodies, IR sensors, bumpers and the subsumption controller"),
    MotionModel("kinematic", KinematicWorld,
                "straight lines at constant speed from event to event, no collisions"),
)}


def make_world(cfg: EnvConfig) -> World:
    """The world of ``cfg.motion`` (a name of :data:`MOTION_MODELS`)."""
    return MOTION_MODELS[cfg.motion].world(cfg)
