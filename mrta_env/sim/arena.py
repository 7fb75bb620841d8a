"""The only place that builds a ``pymunk.Space``: walls, obstacles, collision handlers.

SI units throughout (metres, seconds, kilograms); the arena is centred on the origin. No
gravity: the space is the floor seen from above, and friction against the floor is modelled
by the skid-steer traction model (``mrta_env.dynamics``), not by pymunk.
"""

from __future__ import annotations

from collections.abc import Callable

import pymunk

from ..config import ArenaConfig
from .geometry import obstacle_vertices

ROBOT = 1
WALL = 2
OBSTACLE = 3

COLLISION_NAMES = {WALL: "wall", OBSTACLE: "obstacle", ROBOT: "robot"}


class Arena:
    """A walled rectangular arena with optional rectangular obstacles.

    ``on_contact(shape_a, shape_b)`` is called when two shapes, at least one a robot, start
    touching (pymunk's ``begin`` callback); the world counts collisions from it.
    """

    def __init__(self, cfg: ArenaConfig,
                 on_contact: Callable[[pymunk.Shape, pymunk.Shape], None] | None = None) -> None:
        self.cfg = cfg
        self.half_width = cfg.width / 2
        self.half_height = cfg.height / 2
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.iterations = 10
        self.obstacles: list[pymunk.Shape] = []
        self._add_walls()
        self._add_obstacles()
        self._on_contact = on_contact
        for other in (ROBOT, WALL, OBSTACLE):
            self.space.on_collision(ROBOT, other, begin=self._begin)

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        if self._on_contact is not None:
            a, b = arbiter.shapes
            self._on_contact(a, b)

    def _add_walls(self) -> None:
        hw, hh, t = self.half_width, self.half_height, self.cfg.wall_thickness
        body = self.space.static_body
        # Boxes just outside the floor, overlapping at the corners.
        boxes = [
            ((0.0, -hh - t / 2), (2 * hw + 2 * t, t)),
            ((0.0, hh + t / 2), (2 * hw + 2 * t, t)),
            ((-hw - t / 2, 0.0), (t, 2 * hh + 2 * t)),
            ((hw + t / 2, 0.0), (t, 2 * hh + 2 * t)),
        ]
        for (cx, cy), (w, h) in boxes:
            verts = [(cx - w / 2, cy - h / 2), (cx + w / 2, cy - h / 2),
                     (cx + w / 2, cy + h / 2), (cx - w / 2, cy + h / 2)]
            shape = pymunk.Poly(body, verts)
            shape.friction = 0.5
            shape.collision_type = WALL
            self.space.add(shape)

    def _add_obstacles(self) -> None:
        body = self.space.static_body
        for ob in self.cfg.obstacles:
            shape = pymunk.Poly(body, obstacle_vertices(ob))
            shape.friction = 0.5
            shape.collision_type = OBSTACLE
            self.space.add(shape)
            self.obstacles.append(shape)
