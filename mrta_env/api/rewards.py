"""The team reward: named terms times weights from :class:`mrta_env.config.RewardConfig`.

Each term counts something in one step (:data:`TERM_COUNTS`, printed with the default weights
by :func:`mrta_env.api.tables.reward_table`). Every robot in play receives the same team
reward, ``sum(weight[t] * count[t])``; a robot already out of play gets 0.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..config import RewardConfig
from ..sim.records import Event

# term -> what it counts in a step (the weights are RewardConfig's fields of the same names)
TERM_COUNTS: dict[str, str] = {
    "time": "simulated seconds that passed in the step while work remained (s)",
    "inspection": "inspections performed in the step",
    "completion": "tasks completed in the step",
    "invalid": "masked claims ignored in the step (``invalid_action=\"ignore\"``)",
}
TERMS = tuple(TERM_COUNTS)


def reward_terms(events: Iterable[Event], elapsed: float, invalid: int) -> dict[str, float]:
    """Raw counts of each term for one step (``elapsed`` in seconds)."""
    counts = {"time": float(elapsed), "inspection": 0.0, "completion": 0.0,
              "invalid": float(invalid)}
    for ev in events:
        if ev.kind in ("inspection", "completion"):
            counts[ev.kind] += 1.0
    return counts


def team_reward(counts: dict[str, float], weights: RewardConfig) -> float:
    """Weighted sum of the term counts."""
    return float(sum(getattr(weights, name) * counts[name] for name in TERMS))
