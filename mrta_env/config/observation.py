"""The observation sections: how far past the walls the flat observation's Box reaches
(:class:`ObservationBounds`), and the sizes of the count-independent features
(:class:`FeatureConfig`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from .checks import check, non_negative, positive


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


# Block sizes of the count-independent features (see :mod:`mrta_env.api.features`).
FEATURE_OWN, FEATURE_TASK, FEATURE_MATE = 10, 9, 6


@dataclass(frozen=True)
class FeatureConfig:
    """Sizes and scales of the count-independent features (``observation="features"``):
    ``k_tasks`` task slots, ``k_mates`` teammate slots, ``half_extent`` (m) the arena's half
    size for position scaling."""

    k_tasks: int = 6
    k_mates: int = 3
    half_extent: float = 10.0

    def __post_init__(self) -> None:
        check(isinstance(self.k_tasks, int) and self.k_tasks >= 1
              and isinstance(self.k_mates, int) and self.k_mates >= 0,
              f"features: k_tasks must be an integer >= 1 and k_mates >= 0, got {self}")
        positive("features.half_extent", self.half_extent)

    @property
    def size(self) -> int:
        """Length of the feature vector."""
        return FEATURE_OWN + FEATURE_TASK * self.k_tasks + FEATURE_MATE * self.k_mates

    @property
    def n_actions(self) -> int:
        """Slot actions: wait plus one per task slot."""
        return self.k_tasks + 1

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)
