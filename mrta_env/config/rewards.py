"""The rewards section: weights of the named team-reward terms."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .checks import finite


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the named team-reward terms (see ``mrta_env.rewards``).

    ``time``: per simulated second while work remains (negative: a penalty). ``inspection``: per
    inspection performed. ``completion``: per task completed. ``invalid``: per ignored masked
    action (only with ``invalid_action="ignore"``).
    """

    time: float = -1.0
    inspection: float = 1.0
    completion: float = 5.0
    invalid: float = -1.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            finite(f"rewards.{f.name}", getattr(self, f.name))

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
