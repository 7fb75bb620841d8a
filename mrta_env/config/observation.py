"""The observation-bounds section: how far past the walls the flat observation's Box reaches."""

from __future__ import annotations

from dataclasses import dataclass

from .checks import non_negative


@dataclass(frozen=True)
class ObservationBounds:
    """Bounds of the flat observation vector's Box (``observation="full"`` or ``"own"``).

    Positions and relative vectors may read up to ``margin`` (m) plus ``gps_sigmas`` GPS noise
    standard deviations (``sensors.gps_noise``) beyond the walls: GPS noise or a hard collision
    can push a reading past the floor, and every value is clipped into the Box.
    """

    margin: float = 1.0
    gps_sigmas: float = 6.0

    def __post_init__(self) -> None:
        non_negative("observation_bounds.margin", self.margin)
        non_negative("observation_bounds.gps_sigmas", self.gps_sigmas)
