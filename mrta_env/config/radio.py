"""The radio section: pose broadcasts, loss and latency of the broadcast channel."""

from __future__ import annotations

from dataclasses import dataclass

from .checks import non_negative, positive, probability
from .limits import MIN_PERIOD, at_least


@dataclass(frozen=True)
class RadioConfig:
    """The broadcast channel. Every robot broadcasts its pose every ``pose_period`` (s); each
    copy of any message is lost independently with probability ``loss``, is not heard beyond
    ``range`` (m, from where the sender is; ``None``: unlimited) and is delivered after
    ``latency`` (s). Loss, latency and range apply to the pose broadcasts in both
    coordination modes, and to the protocol messages in ``coordination="distributed"``.

    ``pose_period`` is at least 1 ms (:data:`~mrta_env.config.limits.MIN_PERIOD`) here, and
    at least ``control_period`` in a whole config (a robot reads its pose once per control
    tick; see :mod:`mrta_env.config.limits`)."""

    pose_period: float = 0.5
    loss: float = 0.0
    latency: float = 0.0
    range: float | None = None

    def __post_init__(self) -> None:
        at_least("radio.pose_period", self.pose_period, MIN_PERIOD)
        probability("radio.loss", self.loss)
        non_negative("radio.latency", self.latency)
        if self.range is not None:
            positive("radio.range", self.range)
