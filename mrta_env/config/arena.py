"""The arena section: the walled floor and its static obstacles (metres, radians)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .checks import check, finite, positive


@dataclass(frozen=True)
class Obstacle:
    """A static rectangular obstacle: centre ``(x, y)`` (m), size ``width`` x ``height`` (m),
    rotated by ``angle`` (rad)."""

    x: float
    y: float
    width: float
    height: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "angle"):
            finite(f"obstacle.{name}", getattr(self, name))
        positive("obstacle.width", self.width)
        positive("obstacle.height", self.height)

    @property
    def half_extent(self) -> tuple[float, float]:
        """Half sizes (m) of the axis-aligned box around the rotated rectangle."""
        c, s = abs(math.cos(self.angle)), abs(math.sin(self.angle))
        hw, hh = self.width / 2, self.height / 2
        return hw * c + hh * s, hw * s + hh * c


@dataclass(frozen=True)
class ArenaConfig:
    """The walled arena, centred on the origin (x east, y north).

    ``width`` x ``height`` is the free floor inside the walls (thesis: 20 x 20 m).
    """

    width: float = 20.0
    height: float = 20.0
    wall_thickness: float = 0.1
    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self) -> None:
        positive("arena.width", self.width)
        positive("arena.height", self.height)
        positive("arena.wall_thickness", self.wall_thickness)
        for ob in self.obstacles:
            check(isinstance(ob, Obstacle),
                   f"arena.obstacles entries must be Obstacle, got {ob!r}")
            ex, ey = ob.half_extent  # the rotated rectangle's corners, not its circle
            check(
                abs(ob.x) + ex <= self.width / 2 + 1e-9
                and abs(ob.y) + ey <= self.height / 2 + 1e-9,
                f"obstacle at ({ob.x}, {ob.y}) of {ob.width} x {ob.height} m rotated by "
                f"{ob.angle} rad does not fit inside the {self.width} x {self.height} m arena",
            )
