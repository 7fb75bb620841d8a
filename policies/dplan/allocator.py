"""The distributed planner's configuration and its ideal mode: :class:`DistributedPlanner`.

In ``coordination="ideal"`` it *is* :class:`~policies.lookahead.LookaheadAllocator` (the
same options, the same decisions, bit for bit): the team-wide planner that each robot of
the distributed mode runs on its own belief. The options that only the distributed mode
reads are each robot's planning budget and the timing of its claims (see
:mod:`policies.dplan.robot`).
"""

from __future__ import annotations

from typing import Any

from ..lookahead import LookaheadAllocator

__all__ = ["DistributedPlanner"]


def _count(name: str, value: object) -> int:
    """``value`` as an integer >= 0, else a ValueError naming option ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"dplan option {name} must be an integer >= 0, got {value!r}")
    return value


def _windows(name: str, value: object) -> float:
    """``value`` as a number of bid windows >= 0, else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise ValueError(f"dplan option {name} must be a number >= 0 (bid windows), got "
                         f"{value!r}")
    return float(value)


class DistributedPlanner(LookaheadAllocator):
    """Lookahead's planner, run by every robot on its own belief in the distributed mode.

    The lookahead options (``candidates``, ``focus``, ``window``, ...) configure each
    robot's planner as they configure the ideal one. The robots' own options:
    ``robot_plan_iterations`` (annealing steps of a robot's first plan, >= 0),
    ``robot_iterations`` (annealing steps at each of its later plans, >= 0),
    ``robot_work`` (the most work units one plan of a robot may spend in its annealing,
    >= 0; 0: no cap; units as :class:`~policies.lookahead.anneal.Work`), ``robot_rollout_limit``
    (the largest estimated rollout a robot builds its first plan with, in distance
    comparisons; else the fast constructions), ``settle`` (bid windows a robot's
    announced next claim is on the air before it claims), ``intent_ttl`` (bid windows a
    teammate's announced claim counts) and ``patience`` (bid windows a free robot with
    work left waits for news before it plans again), ``shared_draws`` (each plan's annealing
    draws are seeded by its planning board and the time, not by the robot: robots that
    plan on the same board at the same instant plan alike; False: each robot's own
    generator). ``retire`` as in lookahead (default
    ``"when_useless"``: the env retires a robot that can inspect nothing more)."""

    name = "dplan"

    def __init__(self, *, robot_plan_iterations: int = 1000, robot_iterations: int = 300,
                 robot_work: int = 150_000, robot_rollout_limit: int = 500_000,
                 settle: float = 0.2, intent_ttl: float = 2.0, patience: float = 4.0,
                 shared_draws: bool = True, **lookahead: Any) -> None:
        super().__init__(**lookahead)
        self.robot_plan_iterations = _count("robot_plan_iterations", robot_plan_iterations)
        self.robot_iterations = _count("robot_iterations", robot_iterations)
        self.robot_work = _count("robot_work", robot_work)
        self.robot_rollout_limit = _count("robot_rollout_limit", robot_rollout_limit)
        self.settle = _windows("settle", settle)
        self.intent_ttl = _windows("intent_ttl", intent_ttl)
        self.patience = _windows("patience", patience)
        if not isinstance(shared_draws, bool):
            raise ValueError(f"dplan option shared_draws must be True or False, got "
                             f"{shared_draws!r}")
        self.shared_draws = shared_draws
        if self.patience <= 0:
            raise ValueError("dplan option patience must be > 0 bid windows, got 0")

    def planner_options(self) -> dict[str, Any]:
        """The options of each robot's planner (a :class:`LookaheadAllocator`): the
        lookahead options, with the robot's budgets and a plan kept and repaired across
        its decisions (``replan="repair"``)."""
        return {"candidates": self.candidates, "plan_iterations": self.robot_plan_iterations,
                "iterations": self.robot_iterations, "work": self.robot_work,
                "start": self.start, "replan": "repair", "window": self.window,
                "rollout_limit": min(self.rollout_limit, self.robot_rollout_limit),
                "budget_team": self.budget_team, "uncross": False, "focus": self.focus,
                "targeted": self.targeted, "ruin": self.ruin, "ruin_size": self.ruin_size,
                "retire": "at_end"}

    def __repr__(self) -> str:
        return (f"DistributedPlanner(robot_plan_iterations={self.robot_plan_iterations}, "
                f"robot_iterations={self.robot_iterations}, robot_work={self.robot_work}, "
                f"robot_rollout_limit={self.robot_rollout_limit}, settle={self.settle!r}, "
                f"intent_ttl={self.intent_ttl!r}, patience={self.patience!r}, "
                f"shared_draws={self.shared_draws!r}; "
                f"{super().__repr__()})")
