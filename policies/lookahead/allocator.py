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
2. **The plan**: the previous decision's plan, less what was done since, is kept when it
   still covers exactly the inspections left (the env carried out its claims). At the first
   decision a new plan is built (``start``). With ``start="auto"`` (the default) that is the
   **rollout** (:func:`~policies.lookahead.plan.rollout_plan`) on a board it fits: the
   episode is simulated event by event and at every event each free robot, in index order
   with the choices of the robots before it fixed, picks among its ``candidates`` nearest
   claimable tasks and waiting the one whose completion by the greedy policy (Algorithm 2's
   nearest-pair-first matching, :func:`~policies.lookahead.plan.greedy_completion`) gives
   the lowest makespan (ties: the lower sum of inspection times, then the lower task id,
   waiting last). Its work grows as (candidates + 1) P^2 n for P inspections and n tasks
   (:func:`~policies.lookahead.plan.rollout_work`); when that estimate passes
   ``rollout_limit`` (default 2e6 comparisons, about 1 s here: every thesis board fits, 50
   robots x 50 tasks does not), the plan is instead the cheaper of two **fast
   constructions** (:mod:`policies.lookahead.build`): the episodes of the greedy policy and
   of the online Hungarian, each simulated in the planning model (each is that allocator's
   kinematic episode, to the same completion time). ``start`` ``"rollout"``,
   ``"greedy"``, ``"hungarian"`` forces one.
   When the board changes (a task arrived, a robot was lost, a claim was refused or made
   good by another robot, the uncrossing of step 4 swapped claims) the plan no longer
   covers it. With ``replan="auto"`` (the default) a board the rollout fits is planned again
   from scratch as before (a new construction and ``plan_iterations`` steps), and a larger
   one is **repaired** (:func:`~policies.lookahead.repair.repair_plan`: what was done or may
   no longer be planned is dropped, a task planned too often trimmed, each missing
   inspection put at its cheapest insertion; then ``iterations`` steps); ``replan``
   ``"repair"`` or ``"rebuild"`` forces one. ``replan="always"`` keeps no plan between
   decisions: every decision builds a new one and anneals it ``plan_iterations`` steps, as
   a policy that sees only the present board must (the ablation of the plan's memory; the
   learned allocator's labels come from a planner that keeps its plan,
   ``train/RESULTS.md``).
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
   **Large teams**: with more than ``2 x window`` robots in play (``window``, default 10:
   never on the thesis's teams of at most 20) the steps work in windows
   (:func:`~policies.lookahead.anneal.anneal`): 100 steps at a time take and move
   inspections among the ``window`` robots whose places and planned tasks lie nearest a
   seed robot (the critical robot with probability ``focus``), and every step is evaluated
   **incrementally** (:mod:`policies.lookahead.incremental`): the new plan's execution is
   derived from the recorded one, simulating only the robots whose list changed and those
   whose schedule the change reaches, exactly (the same times as a whole simulation); a
   step costs what it touches, not the whole plan (1,000 robots x 1,000 tasks: about 0.2
   to 0.5 ms a step against 9 to 13 ms for a whole simulation, measured here).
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

**Work budget per decision**, counted, never timed (no clock is read: the same seed gives
the same episode, bit for bit; the annealing draws from a ``random.Random`` seeded from
``reset(seed)``). The annealing's budget is a number of steps, each one evaluation of a
changed plan: ``plan_iterations`` (default 3000) after a new plan, ``iterations`` (default
1000) at the other decisions. A team of m robots in play decides about m / 20 times as often
as one of 20, so with more than ``budget_team`` robots (default 20: the thesis's largest
team) the step budgets are ``iterations x budget_team / m`` (rounded down): the annealing's
work per simulated second stays that of a 20-robot team (100 robots: 200 steps per decision,
1,000 robots: 20). ``work`` caps the annealing's work per decision in **work units**
(:class:`~policies.lookahead.anneal.Work`: one unit is one inspection stepped through in a
plan simulation; a whole evaluation costs the P inspections planned or under way, an
incremental one what it simulates or replays): the annealing stops when the cap is reached
(at most one evaluation past it; default 400,000, above the thesis's largest first
decision, 3000 x 102); 0: no cap.
:attr:`LookaheadAllocator.work_last` and :attr:`LookaheadAllocator.work_total` count the
units, evaluations, steps and windows. Beside the annealing: the construction (the rollout,
(candidates + 1) P^2 n comparisons, on boards it fits only; the fast constructions, about P
numpy matchings of the robots and tasks an event frees), the repair (one simulation plus
one insertion search per missing inspection) and the state (the distances of the robots
that moved since the last decision). With a small budget the plan is the construction,
repaired: ``iterations=0, plan_iterations=0`` plays the better of the greedy and the online
Hungarian's episodes on a large board (the rollout's on a small one).

Measured here on the thesis world ``t24_w00`` (22 December, 2-core host otherwise idle,
pure Python, defaults, the grid's seed; ``mrta bench lookahead-decisions``): 98 decisions in
the kinematic model: mean 97 ms, median 98 ms, max 0.72 s per decision (the first, which
builds the plan; with ``targeted=0, ruin=0`` in the same run: 92 decisions, mean 58 ms, max
0.50 s); in physics 87 decisions, mean 103 ms, max 0.72 s; 5 robots x ``t06_w00``: mean 23
ms, max 86 ms. At scale: ``mrta bench lookahead-scale`` (50 to 1,000 robots on random
worlds, beside the online Hungarian and greedy in the same run) and ``mrta bench allocators
--mode episodes``. The planner of earlier versions (rollout at every new plan, whole-plan
annealing with no cap, the same steps for any team) is
``lookahead[start=rollout,replan=rebuild,window=0,work=0,budget_team=0]``.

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

**Scenario worlds** (issue 34; ``handles`` priorities, deadlines and speeds): a plan is
judged by the episode's objective (:class:`~policies.lookahead.plan.Scenario`,
:func:`~policies.lookahead.plan.evaluate`). In the plan's execution each robot drives at its
own top speed (``team.speeds``), and with deadlines that remove a task
(``deadlines.expired="remove"``) a robot skips a planned visit whose inspection could not end
before the task's deadline (it goes on to its next task at once: a task that cannot be
completed in time is not worth its time), an inspection under way at the deadline is lost,
and a task is missed unless its last inspection ends before it. The cost: under
``"weighted_completion"`` the priority-weighted mean completion time of the open tasks (a
task the plan does not complete counts :data:`~policies.lookahead.plan.MISS_HORIZONS` times
the time to the latest deadline); under ``"missed_weighted"`` the same plus that penalty again
per unit of weight missed, so that a plan missing less weight always wins and, among equal
ones, the one that completes sooner (more slack for what comes); under ``"makespan"`` (speeds
or deadlines with the default objective) the thesis's cost plus the missed penalty. A new
plan is the cheaper by that cost of two event-by-event constructions
(:func:`~policies.lookahead.build.scenario_plan`: the free robots and open tasks matched by
the greedy allocator's objective cost, or earliest deadline first, each pair only if it can
end in time; ``start`` applies to the thesis's world), then annealed as above (whole-plan
evaluations: the windowed, incremental annealing knows the makespan only). At a decision a
free robot claims the first task of its list it can still end in time; with mixed speeds the
claims are not uncrossed (a swap that shortens the legs may lengthen the travel time).
``priority_aware=False`` plans for the makespan, blind to priorities and deadlines (speeds
are still its robots'). In the thesis's world (makespan, no deadlines, one speed) nothing of
this runs: the plans, and the episodes, are those of before, bit for bit.

**Messages**, as the online Hungarian (every robot can compute the same plan from the shared
board and the shared seed, so there are no bids): one ACCEPT per claim, one PERFORMED per
inspection. It runs with ``coordination="ideal"`` only: it has no distributed-mode protocol
(its plug-in declares no robot protocol: :func:`policies.as_distributed` refuses it with a
TypeError).
"""

from __future__ import annotations

import random

import numpy as np

from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision, TeamSpec
from .anneal import Work, anneal, plan_units
from .build import SCENARIO_RULES, greedy_plan, hungarian_plan, scenario_plan
from .plan import (
    MISS_HORIZONS,
    Distances,
    PlanState,
    Scenario,
    evaluate,
    plan_state,
    rollout_plan,
    rollout_work,
    too_late,
)
from .repair import repair_plan

__all__ = ["REPLANS", "STARTS", "LookaheadAllocator", "crosses", "uncrossed"]

STARTS = ("auto", "rollout", "greedy", "hungarian")  # how a new plan is built
REPLANS = ("auto", "repair", "rebuild", "always")  # what a board change does to the plan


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


def _choice(name: str, value: object, allowed: tuple[str, ...]) -> str:
    """``value`` if it is one of ``allowed``, else a ValueError naming option ``name``."""
    if value not in allowed:
        raise ValueError(f"unknown {name} {value!r} for lookahead; expected one of "
                         f"{', '.join(allowed)}")
    return str(value)


def crosses(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    """Whether the segments a-b and c-d (m) cross at a point inside both."""
    def side(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    return (side(a, b, c) * side(a, b, d) < 0) and (side(c, d, a) * side(c, d, b) < 0)


UNCROSS_NUMPY = 16  # claims from which :func:`uncrossed` tests the pairs of a claim in numpy


def _first_crossing(x: int, since: int, robots: np.ndarray, tasks: np.ndarray,
                    robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray) -> int:
    """The first claim y >= ``since`` whose leg crosses claim x's with both robots able to
    take the other's task (the test of :func:`crosses`, in numpy: the same products, bit for
    bit); -1 when none."""
    ra, ja = robots[x], tasks[x]
    rb, jb = robots[since:], tasks[since:]
    a, b = robot_xy[ra], task_xy[ja]
    c, d = robot_xy[rb], task_xy[jb]

    def side(p0, p1, q0, q1, r0, r1):  # noqa: ANN001, ANN202
        return (q0 - p0) * (r1 - p1) - (q1 - p1) * (r0 - p0)

    hit = ((side(a[0], a[1], b[0], b[1], c[:, 0], c[:, 1])
            * side(a[0], a[1], b[0], b[1], d[:, 0], d[:, 1]) < 0)
           & (side(c[:, 0], c[:, 1], d[:, 0], d[:, 1], a[0], a[1])
              * side(c[:, 0], c[:, 1], d[:, 0], d[:, 1], b[0], b[1]) < 0)
           & eligible[ra, jb] & eligible[rb, ja])
    found = np.flatnonzero(hit)
    return int(found[0]) + since if len(found) else -1


def uncrossed(claims: list[tuple[int, int]], robot_xy: np.ndarray, task_xy: np.ndarray,
               eligible: np.ndarray) -> list[tuple[int, int]]:
    """The claims (robot, task) with every pair of crossing legs swapped where both robots
    may take the other's task (each swap shortens the two legs' sum, so this ends). Pairs
    are tried in order (x, then y > x, a swap taking effect at once); from
    :data:`UNCROSS_NUMPY` claims on, each claim's later pairs are tested at once in numpy
    (the same result, in time linear in the claims per pass)."""
    claims = list(claims)
    if len(claims) >= UNCROSS_NUMPY:
        return _uncrossed_numpy(claims, robot_xy, task_xy, eligible)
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


def _uncrossed_numpy(claims: list[tuple[int, int]], robot_xy: np.ndarray,
                     task_xy: np.ndarray, eligible: np.ndarray) -> list[tuple[int, int]]:
    """:func:`uncrossed`'s passes with numpy tests (see there)."""
    robots = np.array([r for r, _ in claims], dtype=np.int64)
    tasks = np.array([j for _, j in claims], dtype=np.int64)
    robot_xy = np.asarray(robot_xy, dtype=float)
    task_xy = np.asarray(task_xy, dtype=float)
    for _ in range(len(claims) ** 2 + 1):
        swapped = False
        for x in range(len(claims) - 1):
            y = _first_crossing(x, x + 1, robots, tasks, robot_xy, task_xy, eligible)
            while y >= 0:
                tasks[x], tasks[y] = tasks[y], tasks[x]
                swapped = True
                y = (_first_crossing(x, y + 1, robots, tasks, robot_xy, task_xy, eligible)
                     if y + 1 < len(claims) else -1)
        if not swapped:
            break
    return [(int(r), int(j)) for r, j in zip(robots, tasks)]


def _head_in_time(state: PlanState, r: int, mine: list[int]) -> list[int]:
    """Robot ``r``'s list with its first task it can still inspect before the deadline moved
    to the head (the visits before it are skipped, as the planning model's execution skips
    them, :func:`~policies.lookahead.plan.too_late`; they stay in the list, so the plan
    still covers the board); the list as it is when every visit is too late."""
    sc = state.scenario
    assert sc is not None
    row = state.dist[state.place[r]]
    for i, j in enumerate(mine):
        if not too_late(sc, r, j, state.now, row[j], state.dwell):
            return mine if i == 0 else [j, *mine[:i], *mine[i + 1:]]
    return mine


class LookaheadAllocator(SnapshotAllocator):
    """Plans the remaining episode in the kinematic model at every decision (a construction,
    kept and repaired across decisions, improved by simulated annealing under a counted
    work budget) and carries out its first claims (see the module docstring). Options:
    ``candidates`` (nearest tasks tried per free robot in a rollout, >= 1),
    ``plan_iterations`` (annealing steps after a new plan, >= 0), ``iterations`` (annealing
    steps at the other decisions, >= 0), ``work`` (the most work units the annealing of one
    decision may spend, >= 0; 0: no cap), ``start`` (how a new plan is built: ``"auto"``,
    ``"rollout"``, ``"greedy"`` or ``"hungarian"``), ``rollout_limit`` (the largest
    estimated rollout, in distance comparisons, that ``start="auto"`` builds, >= 0),
    ``replan`` (what a board change does: ``"auto"``, ``"repair"`` or ``"rebuild"``;
    ``"always"``: a new plan at every decision, none kept),
    ``window`` (robots per annealing window, >= 0; 0: whole plans always), ``budget_team``
    (the team size the step budgets are given for, >= 0; 0: the same steps for any team),
    ``uncross`` (swap crossing claims, step 4 of the module docstring), ``focus`` (0 to 1:
    the probability that an annealing step takes its inspection from the critical robot,
    step 3), ``targeted``, ``ruin`` (0 to 1: the shares of annealing steps that move an
    inspection to its best insertion, or ruin and recreate ``ruin_size`` inspections, >= 1;
    step 3),
    ``retire`` as in :class:`~policies.common.snapshot.SnapshotAllocator` (default
    ``"when_useless"``: a robot whose plan is empty retires), ``priority_aware`` (default
    True: in a scenario world, plan for the episode's objective and the deadlines; False:
    for the makespan, blind to priorities and deadlines, as the thesis's allocators).

    Counters (never times): :attr:`work_last` and :attr:`work_total`
    (:class:`~policies.lookahead.anneal.Work`: the last decision's and the episode's plan
    simulations), :attr:`plans` (plans built from scratch), :attr:`repairs` (decisions
    whose plan was repaired), :attr:`built` (how each new plan was built, by name)."""

    name = "lookahead"

    def __init__(self, candidates: int = 4, plan_iterations: int = 3000,
                 iterations: int = 1000, start: str = "auto",
                 retire: str | None = None, uncross: bool = True, focus: float = 0.5,
                 targeted: float = 0.6, ruin: float = 0.2, ruin_size: int = 5,
                 replan: str = "auto", window: int = 10, work: int = 400_000,
                 rollout_limit: int = 2_000_000, budget_team: int = 20,
                 priority_aware: bool = True) -> None:
        super().__init__(retire=retire, priority_aware=priority_aware)
        self.focus = _share("focus", focus)
        self.targeted = _share("targeted", targeted)
        self.ruin = _share("ruin", ruin)
        self.ruin_size = _positive_int("ruin_size", ruin_size)
        if not isinstance(uncross, (bool, np.bool_)) and uncross != "lists":
            raise ValueError("lookahead option uncross must be True, False or 'lists', got "
                             f"{uncross!r}")
        self.uncross: bool | str = uncross if uncross == "lists" else bool(uncross)
        self.candidates = _positive_int("candidates", candidates)
        self.plan_iterations = _positive_int("plan_iterations", plan_iterations, True)
        self.iterations = _positive_int("iterations", iterations, True)
        self.work = _positive_int("work", work, True)
        self.window = _positive_int("window", window, True)
        self.rollout_limit = _positive_int("rollout_limit", rollout_limit, True)
        self.budget_team = _positive_int("budget_team", budget_team, True)
        self.start = _choice("start", start, STARTS)
        self.replan = _choice("replan", replan, REPLANS)
        self.plan: list[list[int]] | None = None
        self.plans = 0
        self.repairs = 0
        self.built: dict[str, int] = {}
        self.work_last = Work()
        self.work_total = Work()
        self._distances = Distances()
        self._rnd = random.Random(0)

    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        super().reset(team, seed)
        self.plan, self.plans, self.repairs, self.built = None, 0, 0, {}
        self.work_last, self.work_total = Work(), Work()
        self._distances = Distances()
        self._rnd = random.Random(int(self.rng.integers(2 ** 63)))

    def _rollout_fits(self, state: PlanState) -> bool:
        """Whether ``start="auto"`` builds by rollout: its estimated work
        (:func:`~policies.lookahead.plan.rollout_work`) within ``rollout_limit``."""
        return rollout_work(state, self.candidates) <= self.rollout_limit

    def _evaluate(self, state: PlanState, lists: list[list[int]]) -> float:
        """The annealing cost (s) of ``lists``, counted in :attr:`work_last`."""
        cost, _, _ = evaluate(state, lists, max(1, len(state.in_play())))
        self.work_last.units += plan_units(state, lists)
        self.work_last.evaluations += 1
        return cost

    def _scenario_of(self, snap: Snapshot) -> Scenario | None:
        """What this decision's plans are judged by (:class:`~policies.lookahead.plan.
        Scenario`): the team's objective, speeds and the board's priorities and deadlines,
        as far as ``priority_aware`` lets it see them (priority-blind: only the speeds, and
        the makespan); None in the thesis's world (the makespan, no deadlines, one speed),
        whose plans are judged exactly as before scenarios existed."""
        team, b = self.team, snap.board
        assert team is not None
        m, n = len(snap.agents), len(b.remaining)
        aware = self.priority_aware
        objective = team.objective if aware else "makespan"
        deadline = (np.full(n, np.inf) if not aware or b.deadline is None
                    else np.asarray(b.deadline, dtype=float))
        timed = bool(np.isfinite(deadline).any())
        if objective == "makespan" and not timed and team.speeds is None:
            return None
        speeds = (np.full(m, team.speed) if team.speeds is None
                  else np.asarray(team.speeds, dtype=float))
        weight = (np.ones(n) if not aware or b.priority is None
                  else np.asarray(b.priority, dtype=float))
        open_ = np.asarray(b.on_board, dtype=bool) & ~np.asarray(b.complete, dtype=bool)
        left = np.where(open_, np.asarray(b.remaining), 0)
        finite = deadline[np.isfinite(deadline) & open_]
        horizon = max(float(finite.max()) - float(b.time), 1.0) if len(finite) else 1.0
        return Scenario(objective=objective, inv=(1.0 / speeds).tolist(),
                        weight=weight.tolist(), deadline=deadline.tolist(),
                        left=[int(k) for k in left], hard=team.expired == "remove",
                        miss=MISS_HORIZONS * horizon)

    def _scenario_new_plan(self, state: PlanState) -> list[list[int]]:
        """A new plan in a scenario world: the cheapest by the objective of the scenario
        constructions (:func:`~policies.lookahead.build.scenario_plan`, one per rule of
        :data:`~policies.lookahead.build.SCENARIO_RULES`; ties: the first rule)."""
        best: tuple[float, str, list[list[int]]] | None = None
        for rule in SCENARIO_RULES:
            lists = scenario_plan(state, rule)
            cost = self._evaluate(state, lists)
            if best is None or cost < best[0]:
                best = (cost, rule, lists)
        assert best is not None
        self.built[best[1]] = self.built.get(best[1], 0) + 1
        return best[2]

    def _new_plan(self, state: PlanState) -> list[list[int]]:
        """A plan from scratch, built as ``start`` says (``"auto"``: by rollout when it fits
        ``rollout_limit``, else the cheaper of the greedy and the online Hungarian's plans);
        in a scenario world (``state.scenario``) the best scenario construction, whatever
        ``start`` says (:meth:`_scenario_new_plan`)."""
        self.plans += 1
        if state.scenario is not None:
            return self._scenario_new_plan(state)
        how = self.start
        if how == "auto":
            how = "rollout" if self._rollout_fits(state) else "fast"
        if how == "rollout":
            lists = rollout_plan(state, self.candidates)
        elif how == "greedy":
            lists = greedy_plan(state)
        elif how == "hungarian":
            lists = hungarian_plan(state)
        else:
            options = {"greedy": greedy_plan(state), "hungarian": hungarian_plan(state)}
            costs = {k: self._evaluate(state, v) for k, v in options.items()}
            how = min(costs, key=lambda k: (costs[k], k))
            lists = options[how]
        self.built[how] = self.built.get(how, 0) + 1
        return lists

    def _rebuilds(self, state: PlanState) -> bool:
        """Whether a board change builds a new plan (else the plan is repaired)."""
        if self.replan == "auto":
            return self.start == "rollout" or (self.start == "auto"
                                               and self._rollout_fits(state))
        return self.replan == "rebuild"

    def _plan_for(self, state: PlanState) -> tuple[list[list[int]], int]:
        """This decision's plan before the annealing, and its annealing steps."""
        if self.plan is None or self.replan == "always":
            return self._new_plan(state), self.plan_iterations
        lists, dropped, inserted = repair_plan(state, self.plan)
        if dropped == 0 and inserted == 0:
            return lists, self.iterations
        if self._rebuilds(state):
            return self._new_plan(state), self.plan_iterations
        self.repairs += 1
        if inserted:
            self.work_last.units += plan_units(state, lists)
            self.work_last.evaluations += 1
        return lists, self.iterations

    def team_plan(self, snap: Snapshot) -> tuple[PlanState, list[list[int]]]:
        """The planning problem of ``snap`` and one ordered task list per robot for it: the
        construction or the repaired previous plan, then the annealing under the step and
        work budgets (its work in :attr:`work_last`, added to :attr:`work_total`)."""
        team = self.team
        assert team is not None
        self.work_last = Work()
        state = plan_state(snap, team.speed, team.dwell_time, self._distances,
                           None if team.speeds is None else np.asarray(team.speeds))
        state.scenario = self._scenario_of(snap)
        lists, steps = self._plan_for(state)
        playing = len(state.in_play())
        if self.budget_team and playing > self.budget_team:
            steps = steps * self.budget_team // playing
        lists = anneal(state, lists, steps, self._rnd, self.focus, self.targeted, self.ruin,
                       self.ruin_size, self.window, self.work or None, self.work_last)
        self.work_total.add(self.work_last)
        return state, lists

    def _decide(self, snap: Snapshot) -> Decision:
        state, lists = self.team_plan(snap)
        b = snap.board
        sc = state.scenario
        wants: dict[int, tuple[float, int]] = {}  # task -> (distance, robot)
        retire = []
        for r in np.flatnonzero(snap.free & snap.reported).tolist():
            if sc is not None and sc.hard and lists[r]:
                lists[r] = _head_in_time(state, r, lists[r])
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
        planned = {j: r for r, j in claims}  # whose list each claimed task heads
        if self.uncross and (sc is None or snap.speeds is None):
            claims = uncrossed(claims, np.asarray(snap.robot_xy, dtype=float),
                                np.asarray(b.task_xy, dtype=float), snap.eligible)
        rests = {r: lists[planned[j]][1:] for r, j in claims}
        keep = {r: lists[r][1:] for r, _ in claims}
        for r, j in claims:
            assignment[r] = j
            # a swapped claim: its robot keeps its own list ("claims"), or takes over the
            # whole list of the robot it swapped with ("lists")
            lists[r] = rests[r] if self.uncross == "lists" else keep[r]
        self.plan = lists
        return Decision(actions=snap.actions(assignment),
                        messages=snap.performed() + snap.accepts(assignment),
                        retire=tuple(retire))

    def __repr__(self) -> str:
        return (f"LookaheadAllocator(candidates={self.candidates}, "
                f"plan_iterations={self.plan_iterations}, iterations={self.iterations}, "
                f"work={self.work}, start={self.start!r}, replan={self.replan!r}, "
                f"window={self.window}, rollout_limit={self.rollout_limit}, "
                f"budget_team={self.budget_team}, "
                f"uncross={self.uncross!r}, focus={self.focus!r}, "
                f"targeted={self.targeted!r}, ruin={self.ruin!r}, ruin_size={self.ruin_size!r}, "
                f"retire={self.retire!r}"
                + ("" if self.priority_aware else ", priority_aware=False") + ")")
