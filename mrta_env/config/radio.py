"""The radio section: pose broadcasts, loss and latency of the broadcast channel."""

from __future__ import annotations

from dataclasses import dataclass

from .checks import non_negative, positive, probability


@dataclass(frozen=True)
class RadioConfig:
    """The broadcast channel. Every robot broadcasts its pose every ``pose_period`` (s); each
    copy of any message is lost independently with probability ``loss`` and delivered after
    ``latency`` (s)."""

    pose_period: float = 0.5
    loss: float = 0.0
    latency: float = 0.0

    def __post_init__(self) -> None:
        positive("radio.pose_period", self.pose_period)
        probability("radio.loss", self.loss)
        non_negative("radio.latency", self.latency)
