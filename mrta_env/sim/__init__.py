"""The simulation: the arena, the Corobots and their controller, the task board, the radio,
the coordination modes, the clock and the event log, usable without any RL library.

May import numpy, scipy, pymunk and :mod:`mrta_env.config`; never gymnasium, PettingZoo or
pygame, nor :mod:`mrta_env.api` or :mod:`mrta_env.render`.

| module | holds |
|--------|-------|
| ``core`` | :class:`World`: the rules every motion model shares; the motion model interface |
| ``physics`` | :class:`PhysicsWorld`: the physics model, stepped by control ticks |
| ``kinematic`` | :class:`KinematicWorld`: straight lines at constant speed, event to event |
| ``motion`` | :func:`make_world`: the world of a config's motion model |
| ``coordination`` | the ideal and distributed coordination modes (the robots' radio software) |
| ``beliefs`` | what each robot believes in the distributed mode |
| ``messages`` | declared message kinds and their payload schemas; the system kinds |
| ``radio`` | the broadcast channel and its message/byte counts |
| ``arena`` | the only ``pymunk.Space``: walls, obstacles, collision callbacks |
| ``robot`` | ``Team``: the bodies and batched state |
| ``dynamics`` | skid-steer kinematics, command ramps, drive, energy |
| ``sensors`` | IR beams, bumpers, GPS |
| ``controller`` | the subsumption layers, the arbiter and the :class:`Pilot` |
| ``tasks`` | the task board and its rules (MR-ST-TA) |
| ``arrivals``, ``placement`` | arrival processes; the thesis's placement rules |
| ``taskfile`` | task-file CSV I/O |
| ``scenario``, ``deployment``, ``reach`` | checked scenarios; start poses; reachability |
| ``faults``, ``unjam`` | failure times; the progress watchdog and parking spots |
| ``accounts`` | per-robot accounting (times, distance, energy, counts) |
| ``records``, ``views`` | status codes and events; board and render snapshots |
| ``geometry``, ``fmath`` | distances, angle wrapping; bit-stable transcendental functions |
"""

from .core import World
from .kinematic import KinematicWorld
from .motion import make_world, world_class
from .physics import PhysicsWorld
from .records import Event, Status
from .views import BoardView, RenderState

__all__ = ["BoardView", "Event", "KinematicWorld", "PhysicsWorld", "RenderState", "Status",
           "World", "make_world", "world_class"]
