"""The distributed planner: lookahead's planner run by every robot on its own belief
(:class:`DistributedPlanner`, the plug-in ``dplan``).

**Ideal mode.** In ``coordination="ideal"`` it *is* :class:`~policies.lookahead.
LookaheadAllocator` (the same options, the same decisions, bit for bit): the team-wide
planner. The options that only the distributed mode reads are each robot's planning budget
and the timing of its claims.

**Distributed mode** (:class:`policies.dplan.robot.PlannerRobot`, message by message in
that module). Each robot keeps its own copy of lookahead's planner and plans the whole
team's remaining episode from its **own belief** (the tasks it was told of, the inspections
and claims it heard of, its teammates' last broadcast poses; never the simulator's truth),
with the claims its teammates announced taken as made. It plans only while free, and only
when its belief changed (or after ``patience`` windows). What it **sends**: the claim its
plan starts with, as a ``BID (task, distance)``; ``settle`` bid windows later, unless a
teammate announced the same task from nearer (greedy's chain rule: the nearest keeps it), it
claims the task and sends, with the claim's ``ACCEPT``, the team plan it acted on
(``TEAMPLAN``, :mod:`policies.dplan.messages`: one ordered task list per robot), and after
each of its inspections and with every bid the list of the tasks it has inspected
(``INSPECTED``: what a lost ``PERFORMED`` hid from a teammate). A teammate
that receives a plan newer than its own goes on from it: a free one follows its list's head
without planning (the sender planned for it), and its next plan repairs and improves that
plan rather than its own older one, so that the team's plans stay one chain of improvements
as in the ideal mode, not m diverging ones.

**Budget**, counted, never timed (the same seed gives the same episode): each plan is one of
lookahead's decisions with a plan kept and repaired across the robot's plans
(``replan="repair"``), ``robot_plan_iterations`` annealing steps for its first plan and
``robot_iterations`` for the others (scaled down above ``budget_team`` robots in play), at
most ``robot_work`` work units of annealing per plan, and the rollout for a first plan only
where its estimate fits ``robot_rollout_limit``. The annealing's draws are seeded by the
planning board and the time (``shared_draws``), so robots that plan on the same belief at
the same instant plan alike. **Messages**: at most one BID (with one ``INSPECTED``) per plan,
one ``INSPECTED`` after each inspection and one team plan (one part up to 20 robots) per
claim, within the default window budget ``2 (m + n) + 8``.

**Measured** (kinematic, seed 0, ``mrta bench distributed-targets planner``, on 40 and 40
of the 40 shipped worlds at 10 and 20 robots; conditions in ``docs/allocators.md``): at loss
0, +3.7% (10 robots) and +3.6% (20) over ideal lookahead's mean completion time; at loss 0.2
with robot 1 failing at 30 s every task complete, 18.6% and 11.1% below the best thesis
allocator in the distributed mode (the offline Hungarian), with each robot's ``INSPECTED``
reports (9.4% and 8.6% without them).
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
    announced next claim is on the air before it claims: long enough for the teammates'
    bids of the same instant to arrive, so above the radio latency; the default, 0.02
    windows (10 ms), suits a radio without latency; 0: claim at once, with no bid, which at
    loss 0 gave 12 conflicts per run at 20 robots), ``intent_ttl`` (bid windows a
    teammate's announced claim counts) and ``patience`` (bid windows a free robot with
    work left waits for news before it plans again), ``shared_draws`` (each plan's annealing
    draws are seeded by its planning board and the time, not by the robot: robots that
    plan on the same board at the same instant plan alike; False: each robot's own
    generator), ``stall`` (bid windows after which a teammate believed free that does not
    claim the open task its plan starts with is planned around, see
    :mod:`policies.dplan.robot`), ``report_inspections`` (each robot also sends an
    ``INSPECTED`` message, every task it has inspected, after each of its inspections and
    with every bid, and its teammates add what their beliefs missed; False: the system's
    ``PERFORMED`` reports only). ``retire`` as in lookahead (default
    ``"when_useless"``: the env retires a robot that can inspect nothing more)."""

    name = "dplan"

    def __init__(self, *, robot_plan_iterations: int = 1000, robot_iterations: int = 300,
                 robot_work: int = 150_000, robot_rollout_limit: int = 500_000,
                 settle: float = 0.02, intent_ttl: float = 2.0, patience: float = 4.0,
                 shared_draws: bool = True, stall: float = 8.0,
                 report_inspections: bool = True, **lookahead: Any) -> None:
        super().__init__(**lookahead)
        self.robot_plan_iterations = _count("robot_plan_iterations", robot_plan_iterations)
        self.robot_iterations = _count("robot_iterations", robot_iterations)
        self.robot_work = _count("robot_work", robot_work)
        self.robot_rollout_limit = _count("robot_rollout_limit", robot_rollout_limit)
        self.settle = _windows("settle", settle)
        self.intent_ttl = _windows("intent_ttl", intent_ttl)
        self.patience = _windows("patience", patience)
        self.stall = _windows("stall", stall)
        if not isinstance(shared_draws, bool):
            raise ValueError(f"dplan option shared_draws must be True or False, got "
                             f"{shared_draws!r}")
        self.shared_draws = shared_draws
        if not isinstance(report_inspections, bool):
            raise ValueError(f"dplan option report_inspections must be True or False, got "
                             f"{report_inspections!r}")
        self.report_inspections = report_inspections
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
                f"shared_draws={self.shared_draws!r}, stall={self.stall!r}, "
                f"report_inspections={self.report_inspections!r}; "
                f"{super().__repr__()})")
