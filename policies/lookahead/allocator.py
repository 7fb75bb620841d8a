"""Look-ahead allocation: plan the whole remaining episode in the kinematic model, execute its
first steps, re-plan at the next decision.

**The planning model** is the env's ideal-mode rules in the kinematic motion model
(:mod:`mrta_env.sim.kinematic`): robots drive in straight lines at the team's top speed, an
inspection takes the dwell time, every inspection of a task is by a distinct robot, and a task
has one holder at a time (the next inspector may only claim it once the previous one has
inspected it). A plan is one ordered task list per robot in play; it executes like a schedule
(:func:`~policies.lookahead.plan.execute`): a free robot claims the next task of its list as
soon as nobody holds it, and waits while somebody does (two robots waiting for one task: the
nearer claims it, as the env resolves simultaneous claims). The planned makespan is the time of
the last planned inspection, which is the episode's completion time (the largest robot clock:
every robot either retires earlier or runs to the end).

**Each decision** (online: only the board view, through the :class:`~policies.common.snapshot.
Snapshot`; never the world or future arrivals):

1. The planning state is read from the board: free robots at their GPS positions, a robot
   driving to its task frees at its straight-line arrival plus the dwell time, the
   inspections left per task (minus the one under way), who inspected what.
2. The previous decision's plan, less what was done since, is kept when it still covers
   exactly the inspections left (the env carried out its claims); otherwise (first decision, a
   task arrived, a robot failed) a new plan is built by **rollout**
   (:func:`~policies.lookahead.plan.rollout_plan`): the episode is simulated event by event and
   at every event each free robot, in index order with the choices of the robots before it
   fixed, picks among its ``candidates`` nearest claimable tasks and waiting the one whose
   completion by the greedy policy (Algorithm 2's nearest-pair-first matching,
   :func:`~policies.lookahead.plan.greedy_completion`) gives the lowest makespan (ties: the
   lower sum of inspection times, then the lower task id, waiting last).
3. The plan is improved by simulated annealing over the lists
   (:func:`~policies.lookahead.anneal.anneal`: move one
   planned inspection to another place in any robot's list, or swap two; cost = makespan
   + 0.02 x the mean planned inspection time; the best plan seen is kept): ``plan_iterations``
   steps after a new plan, ``iterations`` steps at every other decision. With probability
   ``focus`` (default 0.5) a step takes its inspection from the current plan's **critical
   robot**, the one whose inspection ends last (the makespan waits for it), else from a
   robot drawn uniformly; ``focus=0`` is the annealing of earlier versions, draw for draw.
   Measured on the 16 thesis points (10 worlds each, the grid's seeds; ``focus=0.5``
   against ``focus=0``, both without the informed moves below, with the controller before
   ``avoid_goal_turn``): kinematic completion lower
   at 14 of the 16 points, -6.1 to +1.6% per point (mean -1.8%; 5 x 6 is the one clearly
   worse); physics lower at 11, -8.7 to +2.3% (mean -1.9%); 0.3 and 0.7 gave kinematic
   means of -1.0 and -1.4%, and ``focus=0.5`` with ``plan_iterations=10000`` -1.8%
   (physics -0.9%), so neither is the default. It costs about 3% more CPU per episode.
   A step then changes the plan in one of three ways. With probability ``ruin`` (default
   0.2) it takes out the inspection and the ``ruin_size - 1`` (default 4) planned
   inspections of other tasks nearest to it and puts each back, in a random order, where a
   cheap estimate (the robot's planned finish plus the dwell and the detour of the
   insertion) has it end earliest (ruin and recreate); else with probability ``targeted``
   (default 0.6) it moves the inspection to that best insertion in another robot's list;
   else it moves the inspection to a random place of a random robot's list, or swaps it
   with one of that robot's (with ``targeted=0`` and ``ruin=0`` the annealing draws as
   before these moves existed). Measured on the 16 thesis points (10 worlds each, the
   grid's seeds; the defaults against ``targeted=0, ruin=0``): kinematic completion lower
   at 12 of the 16 points and never more than 0.6% higher, mean -3.7% (10 x 18: -7.5%);
   physics (the controller with ``avoid_goal_turn``) lower at 11, -9.8 to +5.6% per point
   (mean -3.0%), for about 1.7x (physics) and 1.8x (kinematic) the CPU time per episode.
4. Every free robot whose next planned task is claimable claims it (at most one claim per
   task: the nearest robot, the env's rule); the others wait. With ``uncross=True`` (the
   default) two of these claims whose straight legs cross are swapped when each robot may
   take the other's task (repeated until no pair crosses: each swap shortens the two legs'
   sum, so it ends); the rest of each robot's list is kept, and the next decision re-plans
   if the swap left it wrong. The planning model has no collisions, so a plan may send two
   robots across each other's path; the physics model makes them avoid each other, and a
   matching that minimises the sum of distances (the Hungarian's) never crosses. Measured
   on the 16 thesis points (10 worlds each; lookahead with against without it): physics
   completion (with the controller of that time) -10.9 to +0.8% (mean -4.7%), kinematic
   -3.5 to +3.4% (mean +0.5%); without it (``uncross=False``) the planner is that of
   earlier versions. Under
   ``retire="when_useless"`` (the default) a free robot whose list is empty while no more
   tasks are expected retires (its schedule is done; it cannot shorten the episode), as the
   Hungarian schedules do.

**Time budget per decision**, deterministic (no clock is read): one rollout of at most
``(candidates + 1)`` greedy completions per free robot per planned event (first decision
and re-plans only), plus ``plan_iterations`` or ``iterations`` annealing steps, each one
plan simulation (linear in the inspections left) after at most ``ruin_size`` insertion
searches (each linear in the inspections planned). Measured here (22 December, 2-core
host otherwise idle, pure Python, defaults, the grid's seed; ``PYTHONPATH=. python
bench/lookahead_decisions.py``): on the 20-robot, 24-task world ``t24_w00`` (102
inspections), 98 decisions in the kinematic model: mean 97 ms, median 98 ms, max 0.72 s
per decision (the first, which builds the plan; with ``targeted=0, ruin=0`` in the same
run: 92 decisions, mean 58 ms, max 0.50 s); in physics 87 decisions, mean 103 ms, max
0.72 s; 5 robots x ``t06_w00``: mean 23 ms, max 86 ms. The annealing draws from a
``random.Random`` seeded from ``reset(seed)``: the same seed gives the same episode, bit for
bit.

**Measured** (``mrta evaluate --grid thesis``, 10 worlds per point, mean completion time):
the README's tables give the figures of the final code in both models (the physics ones
move with every change of the physics controller). In the kinematic model, which has no
controller, it is below the best of spatial_queue, greedy, auction and hungarian at all 16
thesis points, by less than 10% only at 10 x 6, 15 x 6, 20 x 6 and 20 x 12. At the three
6-task points the env's one-holder rule leaves little room: its optima
(``baselines.optimal``, ``hold="claim"``, proven on every world) are 4.8 to 6.6% below the
best of the four, and lookahead is within about 2% of them (mean over the worlds); at 20 x
12 the best known schedules are 10.7% below the best of the four. ``iterations=1000`` (the
default; 300 before) was chosen by measurement: with the controller and ``focus=0`` of that
time it lowered the physics completion time at 13 of the 16 points (20 x 12: 84.8 to 80.2
s, 20 x 18: 91.4 to 82.8 s) and the kinematic one at 15.

**Messages**, as the online Hungarian (every robot can compute the same plan from the shared
board and the shared seed, so there are no bids): one ACCEPT per claim, one PERFORMED per
inspection. It runs with ``coordination="ideal"`` only: it has no distributed-mode protocol
(its plug-in declares no robot protocol: :func:`policies.as_distributed` refuses it with a
TypeError).
"""

from __future__ import annotations

import math
import random

import numpy as np

from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision, TeamSpec
from .anneal import anneal
from .plan import PlanState, greedy_completion, plan_state, rollout_plan

__all__ = ["STARTS", "LookaheadAllocator", "crosses", "uncrossed"]

STARTS = ("rollout", "greedy")  # how a new plan is built


def _positive_int(name: str, value: object, allow_zero: bool = False) -> int:
    low = 0 if allow_zero else 1
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"lookahead option {name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _share(name: str, value: object) -> float:
    """``value`` as a probability in [0, 1], else a ValueError naming option ``name``."""
    if not (isinstance(value, (int, float)) and not isinstance(value, bool)
            and 0.0 <= value <= 1.0):
        raise ValueError(f"lookahead option {name} must be a number in [0, 1], got {value!r}")
    return float(value)


def crosses(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    """Whether the segments a-b and c-d (m) cross at a point inside both."""
    def side(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    return (side(a, b, c) * side(a, b, d) < 0) and (side(c, d, a) * side(c, d, b) < 0)


def uncrossed(claims: list[tuple[int, int]], robot_xy: np.ndarray, task_xy: np.ndarray,
               eligible: np.ndarray) -> list[tuple[int, int]]:
    """The claims (robot, task) with every pair of crossing legs swapped where both robots
    may take the other's task (each swap shortens the two legs' sum, so this ends)."""
    claims = list(claims)
    for _ in range(len(claims) ** 2 + 1):
        swapped = False
        for x in range(len(claims)):
            for y in range(x + 1, len(claims)):
                (ra, ja), (rb, jb) = claims[x], claims[y]
                if (eligible[ra, jb] and eligible[rb, ja]
                        and crosses(robot_xy[ra], task_xy[ja], robot_xy[rb], task_xy[jb])):
                    claims[x], claims[y] = (ra, jb), (rb, ja)
                    swapped = True
        if not swapped:
            break
    return claims


class LookaheadAllocator(SnapshotAllocator):
    """Plans the remaining episode in the kinematic model at every decision (rollout over
    greedy, then simulated annealing) and carries out its first claims (see the module
    docstring). Options: ``candidates`` (nearest tasks tried per free robot in a rollout,
    >= 1), ``plan_iterations`` (annealing steps after a new plan, >= 0), ``iterations``
    (annealing steps at the other decisions, >= 0), ``start`` (``"rollout"`` or
    ``"greedy"``: how a new plan is built), ``uncross`` (swap crossing claims, step 4 of
    the module docstring), ``focus`` (0 to 1: the probability that an annealing step takes its
    inspection from the critical robot, step 3), ``targeted``, ``ruin`` (0 to 1: the
    shares of annealing steps that move an inspection to its best insertion, or ruin and
    recreate ``ruin_size`` inspections, >= 1; step 3), ``retire`` as in
    :class:`~policies.common.snapshot.SnapshotAllocator` (default ``"when_useless"``: a robot
    whose plan is empty retires)."""

    name = "lookahead"

    def __init__(self, candidates: int = 4, plan_iterations: int = 3000,
                 iterations: int = 1000, start: str = "rollout",
                 retire: str | None = None, uncross: bool = True, focus: float = 0.5,
                 targeted: float = 0.6, ruin: float = 0.2, ruin_size: int = 5) -> None:
        super().__init__(retire=retire)
        self.focus = _share("focus", focus)
        self.targeted = _share("targeted", targeted)
        self.ruin = _share("ruin", ruin)
        self.ruin_size = _positive_int("ruin_size", ruin_size)
        if not isinstance(uncross, (bool, np.bool_)):
            raise ValueError(f"lookahead option uncross must be True or False, got {uncross!r}")
        self.uncross = bool(uncross)
        self.candidates = _positive_int("candidates", candidates)
        self.plan_iterations = _positive_int("plan_iterations", plan_iterations, True)
        self.iterations = _positive_int("iterations", iterations, True)
        if start not in STARTS:
            raise ValueError(f"unknown start {start!r} for lookahead; expected one of "
                             f"{', '.join(STARTS)}")
        self.start = start
        self.plan: list[list[int]] | None = None
        self.plans = 0
        self._rnd = random.Random(0)

    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        super().reset(team, seed)
        self.plan, self.plans = None, 0
        self._rnd = random.Random(int(self.rng.integers(2 ** 63)))

    def _kept(self, state: PlanState) -> list[list[int]] | None:
        """The previous plan less what was done, if it still covers exactly what is left."""
        if self.plan is None or len(self.plan) != state.m:
            return None
        lists = []
        count = [0] * state.n
        for r, old in enumerate(self.plan):
            mine = [j for j in old if j not in state.banned[r] and state.need[j] > 0]
            if state.ready[r] == math.inf and mine:
                return None
            for j in mine:
                count[j] += 1
            lists.append(mine)
        return lists if count == state.need else None

    def _new_plan(self, state: PlanState) -> list[list[int]]:
        self.plans += 1
        if self.start == "greedy":
            lists: list[list[int]] = [[] for _ in range(state.m)]
            greedy_completion(state, lists)
            return lists
        return rollout_plan(state, self.candidates)

    def _decide(self, snap: Snapshot) -> Decision:
        team = self.team
        assert team is not None
        state = plan_state(snap, team.speed, team.dwell_time)
        lists = self._kept(state)
        if lists is None:
            lists = anneal(state, self._new_plan(state), self.plan_iterations, self._rnd,
                           self.focus, self.targeted, self.ruin, self.ruin_size)
        else:
            lists = anneal(state, lists, self.iterations, self._rnd, self.focus,
                           self.targeted, self.ruin, self.ruin_size)
        b = snap.board
        wants: dict[int, tuple[float, int]] = {}  # task -> (distance, robot)
        retire = []
        for r in np.flatnonzero(snap.free & snap.reported).tolist():
            if not lists[r]:
                if not b.more_arrivals and self.retire == "when_useless":
                    retire.append(snap.agents[r])
                continue
            j = lists[r][0]
            if not snap.eligible[r, j]:
                continue
            key = (float(state.dist[state.n + r][j]), r)
            if j not in wants or key < wants[j]:
                wants[j] = key
        assignment = np.full(len(snap.agents), -1, dtype=np.int64)
        claims = [(r, j) for j, (_, r) in wants.items()]
        if self.uncross:
            claims = uncrossed(claims, np.asarray(snap.robot_xy, dtype=float),
                                np.asarray(b.task_xy, dtype=float), snap.eligible)
        for r, j in claims:
            assignment[r] = j
            lists[r] = lists[r][1:]
        self.plan = lists
        return Decision(actions=snap.actions(assignment),
                        messages=snap.performed() + snap.accepts(assignment),
                        retire=tuple(retire))

    def __repr__(self) -> str:
        return (f"LookaheadAllocator(candidates={self.candidates}, "
                f"plan_iterations={self.plan_iterations}, iterations={self.iterations}, "
                f"start={self.start!r}, uncross={self.uncross!r}, focus={self.focus!r}, "
                f"targeted={self.targeted!r}, ruin={self.ruin!r}, ruin_size={self.ruin_size!r}, "
                f"retire={self.retire!r})")
