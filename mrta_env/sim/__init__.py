"""The simulation: the arena, the Corobots and their controller, the task board, the radio,
the clock and the event log, usable without any RL library.

May import numpy, scipy, pymunk and :mod:`mrta_env.config`; never gymnasium, PettingZoo or
pygame, nor :mod:`mrta_env.api` or :mod:`mrta_env.render`.

| module | holds |
|--------|-------|
| ``core`` | :class:`WorldCore`: the rules and bookkeeping every motion model shares |
| ``world`` | :class:`World`: the physics model, stepped by control ticks |
| ``kinematic`` | :class:`KinematicWorld`: straight lines at constant speed, event to event |
| ``arena`` | the only ``pymunk.Space``: walls, obstacles, collision callbacks |
| ``robot`` | ``Team``: the bodies and batched state |
| ``dynamics`` | skid-steer kinematics, command ramps, drive, energy |
| ``sensors`` | IR beams, bumpers, GPS |
| ``controller`` | the subsumption layers, the arbiter and the :class:`Pilot` |
| ``radio`` | the broadcast channel and its message/byte counts |
| ``tasks`` | the task board and its rules (MR-ST-TA) |
| ``arrivals``, ``placement`` | arrival processes; the thesis's placement rules |
| ``taskfile`` | task-file CSV I/O |
| ``scenario``, ``deployment``, ``reach`` | checked scenarios; start poses; reachability |
| ``accounts`` | per-robot accounting (times, distance, energy, counts) |
| ``records``, ``views`` | status codes and events; board and render snapshots |
| ``geometry`` | pairwise distances, angle wrapping |
"""

from ..config import EnvConfig
from .core import WorldCore
from .kinematic import KinematicWorld
from .records import Event, Status
from .views import BoardView, RenderState
from .world import World

__all__ = ["BoardView", "Event", "KinematicWorld", "RenderState", "Status", "World",
           "WorldCore", "make_world"]


def make_world(cfg: EnvConfig) -> WorldCore:
    """The world of ``cfg.motion``: :class:`World` (physics) or :class:`KinematicWorld`."""
    return KinematicWorld(cfg) if cfg.motion == "kinematic" else World(cfg)
