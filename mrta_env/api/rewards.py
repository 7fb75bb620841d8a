"""The team reward: named terms times weights from :class:`mrta_env.config.RewardConfig`.

Each term counts something in one step (:data:`TERM_COUNTS`, printed with the default weights
by :func:`mrta_env.api.tables.reward_table`). Every robot in play receives the same team
reward, ``sum(weight[t] * count[t])``; a robot already out of play gets 0.

The counts follow the config's ``objective``: with ``"makespan"`` (the default) as
:data:`TERM_COUNTS` says; with ``"weighted_completion"`` the ``time`` term counts the
priority-weighted task-seconds of the step (each task on the board adds its priority per
second: :meth:`~mrta_env.sim.core.World.weighted_wait`, so that an episode's sum is its
weighted completion time less the weighted arrival times) and ``completion`` the priorities
of the tasks completed; with ``"missed_weighted"`` ``time`` is as for the makespan and
``completion`` counts priorities, so that a task that expires forgoes its weight.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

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


def reward_terms(events: Iterable[Event], elapsed: float, invalid: int,
                 objective: str = "makespan", weighted_wait: float = 0.0,
                 priority: Sequence[float] | np.ndarray | None = None) -> dict[str, float]:
    """Raw counts of each term for one step (``elapsed`` in seconds) under ``objective``
    (see the module docstring; ``weighted_wait``, s, and the tasks' ``priority`` are read
    only by the weighted objectives)."""
    weighted = objective != "makespan"
    time = weighted_wait if objective == "weighted_completion" else elapsed
    counts = {"time": float(time), "inspection": 0.0, "completion": 0.0,
              "invalid": float(invalid)}
    for ev in events:
        if ev.kind == "inspection":
            counts["inspection"] += 1.0
        elif ev.kind == "completion":
            counts["completion"] += float(priority[ev.task]) if weighted and \
                priority is not None else 1.0
    return counts


def team_reward(counts: dict[str, float], weights: RewardConfig) -> float:
    """Weighted sum of the term counts."""
    return float(sum(getattr(weights, name) * counts[name] for name in TERMS))
