"""The simulated annealing of :mod:`policies.lookahead`'s plans (:func:`anneal`): its cost (the
planned makespan plus a small share of the mean inspection time,
:func:`policies.lookahead.plan.plan_cost`, or in a scenario world the objective's,
:func:`policies.lookahead.plan.evaluate`), the robot a step takes an inspection from
(:func:`pick_source`), and the changes a step makes: an informed one (best insertion,
:func:`best_insertion`; ruin and recreate, :func:`ruin_recreate`) or a random move or swap
(:func:`_propose`), each taken back when rejected (:func:`_take_back`). Small teams evaluate
every step by a whole simulation (:func:`policies.lookahead.plan.execute`), large ones in
windows of nearby robots with incremental evaluation
(:mod:`policies.lookahead.incremental`); what it costs is counted in :class:`Work`.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from .incremental import Trace, nearest_robots
from .plan import COST_WEIGHT, PlanState, evaluate, plan_cost

__all__ = ["COST_WEIGHT", "TEMPERATURE", "WINDOW_STEPS", "Work", "anneal", "best_insertion",
           "pick_source", "plan_units", "ruin_recreate"]

TEMPERATURE = 0.02  # annealing start temperature, as a share of the planned horizon
WINDOW_STEPS = 100  # annealing steps per window (windowed annealing)


@dataclass
class Work:
    """What plan simulations cost, counted (never timed): ``units``, inspections stepped
    through (the work unit: a whole plan's evaluation costs its P planned and held
    inspections, an incremental one the occupations it simulates or replays, see
    :mod:`policies.lookahead.incremental`); ``evaluations``, plan
    simulations; ``steps``, annealing steps drawn; ``windows``, windows annealed."""

    units: int = 0
    evaluations: int = 0
    steps: int = 0
    windows: int = 0

    def add(self, other: Work) -> None:
        """Add ``other``'s counts to these."""
        self.units += other.units
        self.evaluations += other.evaluations
        self.steps += other.steps
        self.windows += other.windows


def plan_units(state: PlanState, lists: list[list[int]], robots: list[int] | None = None
               ) -> int:
    """Work units of one evaluation of ``lists``: the inspections planned plus those under
    way, of ``robots`` (default: every robot in play)."""
    robots = state.in_play() if robots is None else robots
    return sum(len(lists[r]) + (state.holding[r] >= 0) for r in robots)


def _cost(state: PlanState, lists: list[list[int]], robots: int,
          finish: list[float] | None = None) -> tuple[float, float, int]:
    """(cost, makespan s, critical robot) of a plan: the objective's cost of
    :func:`~policies.lookahead.plan.evaluate` (``finish``: see
    :func:`~policies.lookahead.plan.execute`)."""
    if finish is not None:
        finish[:] = [state.now] * len(finish)
    return evaluate(state, lists, robots, finish)


def pick_source(robots: list[int], critical: int, focus: float, rnd: random.Random) -> int:
    """The robot an annealing step takes an inspection from: the critical robot with
    probability ``focus`` (when there is one, ``critical >= 0``), else one of ``robots``
    drawn uniformly. With ``focus=0`` or no critical robot it makes exactly one draw,
    ``rnd.randrange(len(robots))``."""
    if focus > 0.0 and critical >= 0 and rnd.random() < focus:
        return critical
    return robots[rnd.randrange(len(robots))]


def best_insertion(state: PlanState, lists: list[list[int]], finish: list[float],
                    robots: list[int], a: int, j: int) -> tuple[float, int, int] | None:
    """Where inspection ``j`` (taken from robot ``a``; -1: from none) would end earliest by a
    cheap estimate: ``(estimated finish s, robot, position)`` among ``robots`` other than
    ``a`` that may take it, minimising the robot's planned finish time plus the dwell and
    the detour of inserting ``j`` at the position over the robot's speed (ties: lower robot,
    then earlier position); None when no robot may take it."""
    dist, banned, place = state.dist, state.banned, state.place
    invs = None if state.scenario is None else state.scenario.inv
    inv = 1.0 / state.speed
    best: tuple[float, int, int] | None = None
    for b in robots:
        lb = lists[b]
        if b == a or j in banned[b] or j in lb:
            continue
        if invs is not None:
            inv = invs[b]
        prev = place[b]
        base = finish[b] + state.dwell
        for q in range(len(lb) + 1):
            if q < len(lb):
                k = lb[q]
                detour = dist[prev][j] + dist[j][k] - dist[prev][k]
                prev = k
            else:
                detour = dist[prev][j]
            key = base + detour * inv
            if best is None or key < best[0]:
                best = (key, b, q)
    return best


def ruin_recreate(state: PlanState, lists: list[list[int]], finish: list[float],
                   robots: list[int], a: int, p: int, size: int,
                   rnd: random.Random) -> bool:
    """Take out inspection ``p`` of robot ``a`` and the ``size - 1`` planned inspections of
    other tasks nearest to its task, then put each back (in a random order) at its best
    insertion (:func:`best_insertion`, the estimates updated after each). Changes
    ``lists`` in place; returns False (``lists`` then partly changed: the caller restores
    it) when one cannot be put back."""
    dist = state.dist
    j = lists[a][p]
    row = dist[j]
    near = sorted((row[k], r, i) for r in robots for i, k in enumerate(lists[r])
                  if k != j)[:size - 1]
    out = [(a, p)] + [(r, i) for _, r, i in near]
    taken = [lists[r][i] for r, i in out]
    for r, i in sorted(out, key=lambda x: -x[1]):
        del lists[r][i]
    rnd.shuffle(taken)
    est = finish[:]
    for k in taken:
        spot = best_insertion(state, lists, est, robots, -1, k)
        if spot is None:
            return False
        key, b, q = spot
        lists[b].insert(q, k)
        est[b] = key
    return True


# how to take back a rejected annealing step: ("lists", {robot: copy of its list} for every
# robot the step could change) after a ruin,
# ("move", a, p, b, q) after moving robot a's inspection p to place q of robot b's list,
# ("swap", a, p, b, q) after swapping robot a's inspection p with robot b's inspection q
Undo = tuple  # (kind, ...): see above


def _propose(state: PlanState, lists: list[list[int]], finish: list[float],
             robots: list[int], a: int, rnd: random.Random, targeted: float, ruin: float,
             ruin_size: int) -> Undo | None:
    """One annealing step's change to ``lists`` (in place), taking an inspection of robot
    ``a`` (see :func:`anneal`); returns how to take it back, or None when the draw gives no
    valid change (``lists`` is then as it was)."""
    la = lists[a]
    p = rnd.randrange(len(la))
    j = la[p]
    if ruin > 0.0 and rnd.random() < ruin:
        saved = {r: list(lists[r]) for r in robots}
        if not ruin_recreate(state, lists, finish, robots, a, p, ruin_size, rnd):
            for r, x in saved.items():
                lists[r] = x
            return None
        return ("lists", saved)
    if targeted > 0.0 and rnd.random() < targeted:
        spot = best_insertion(state, lists, finish, robots, a, j)
        if spot is None:
            return None
        _, b, q = spot
        del la[p]
        lists[b].insert(q, j)
        return ("move", a, p, b, q)
    b = robots[rnd.randrange(len(robots))]
    lb = lists[b]
    if rnd.random() < 0.6:  # move
        if b != a and (j in lb or j in state.banned[b]):
            return None
        del la[p]
        q = rnd.randrange(len(lb) + 1)
        lb.insert(q, j)
        return ("move", a, p, b, q)
    if b == a or not lb:  # swap
        return None
    q = rnd.randrange(len(lb))
    k = lb[q]
    if k in la or j in lb or j in state.banned[b] or k in state.banned[a]:
        return None
    la[p], lb[q] = k, j
    return ("swap", a, p, b, q)


def _changed(lists: list[list[int]], undo: Undo) -> list[int]:
    """The robots whose lists the step that returned ``undo`` changed."""
    if undo[0] == "lists":
        return [r for r, x in undo[1].items() if lists[r] != x]
    return [undo[1]] if undo[1] == undo[3] else [undo[1], undo[3]]


def _take_back(lists: list[list[int]], undo: Undo) -> None:
    """Undo the change :func:`_propose` made (``undo`` is what it returned)."""
    if undo[0] == "lists":
        for r, x in undo[1].items():
            lists[r] = x
        return
    _, a, p, b, q = undo
    if undo[0] == "move":
        lists[a].insert(p, lists[b].pop(q))
    else:
        lists[a][p], lists[b][q] = lists[b][q], lists[a][p]


def anneal(state: PlanState, lists: list[list[int]], iterations: int,
           rnd: random.Random, focus: float = 0.0, targeted: float = 0.0,
           ruin: float = 0.0, ruin_size: int = 3, window: int = 0,
           max_work: int | None = None, work: Work | None = None) -> list[list[int]]:
    """Improve ``lists`` by at most ``iterations`` steps of simulated annealing and at most
    ``max_work`` work units (:class:`Work`; None: no cap), whichever ends first; returns the
    best plan seen (``lists`` itself when nothing was better); ``work`` (when given) counts
    what it cost. A step takes one planned inspection:
    with probability ``focus`` (0 to 1) from the current plan's critical robot (the one
    whose inspection ends last), else from a robot drawn uniformly. Then, with probability
    ``ruin`` it takes out that inspection and the ``ruin_size - 1`` nearest others and puts
    each back at its best insertion (:func:`ruin_recreate`); else with probability
    ``targeted`` it moves the inspection to its best insertion in another robot's list
    (:func:`best_insertion`); else it moves it to a random place of any robot's list that
    may take it, or swaps it with one of another robot's. With ``focus``, ``targeted`` and
    ``ruin`` all 0 it draws exactly as before those options existed.

    With ``window`` > 0, more than ``2 x window`` robots in play and the positions known
    (``state.task_xy``, ``state.robot_xy``) the steps work in windows: :data:`WINDOW_STEPS`
    steps at a time take their inspections from, and move them among, the ``window`` robots
    nearest a seed robot
    (:func:`~policies.lookahead.incremental.nearest_robots`; the seed: the critical robot
    with probability ``focus``, else a robot drawn uniformly), each step evaluated
    incrementally and exactly (:class:`~policies.lookahead.incremental.Trace`: its cost
    grows with what the change touches, not with the plan); each window ends on the best
    plan it saw (in the thesis's world only: the incremental evaluation knows the makespan
    alone). Otherwise (the thesis's teams with the default ``window``, and every plan with a
    :attr:`~policies.lookahead.plan.PlanState.scenario`) every step evaluates the whole plan
    (:func:`~policies.lookahead.plan.evaluate`), as before windows existed."""
    work = Work() if work is None else work
    robots = [r for r in range(state.m) if state.ready[r] < math.inf]
    if iterations <= 0 or len(robots) == 0 or not any(lists[r] for r in robots):
        return lists
    if (window > 0 and len(robots) > 2 * window and state.task_xy is not None
            and state.robot_xy is not None and state.scenario is None):
        return _anneal_windows(state, lists, iterations, rnd, focus, targeted, ruin,
                               ruin_size, window, max_work, work)
    lists = [list(x) for x in lists]
    unit = plan_units(state, lists)
    cap = math.inf if max_work is None else max_work
    track = targeted > 0.0 or ruin > 0.0  # keep the robots' planned finish times
    finish, trial = [state.now] * state.m, [state.now] * state.m
    cost, makespan, critical = _cost(state, lists, len(robots), finish if track else None)
    work.units += unit
    work.evaluations += 1
    best_cost, best = cost, [list(x) for x in lists]
    start = TEMPERATURE * max(makespan - state.now, 1e-6)
    for it in range(iterations):
        if work.units + unit > cap:
            break
        work.steps += 1
        temp = start * (1.0 - it / iterations)
        a = pick_source(robots, critical, focus, rnd)
        if not lists[a]:
            continue
        undo = _propose(state, lists, finish, robots, a, rnd, targeted, ruin, ruin_size)
        if undo is None:
            continue
        new, _, crit = _cost(state, lists, len(robots), trial if track else None)
        work.units += unit
        work.evaluations += 1
        if new <= cost or (temp > 0 and rnd.random() < math.exp((cost - new) / temp)):
            cost, critical = new, crit
            if track:
                finish, trial = trial, finish
            if new < best_cost:
                best_cost, best = new, [list(x) for x in lists]
        else:
            _take_back(lists, undo)
    return best


def _anneal_windows(state: PlanState, lists: list[list[int]], iterations: int,
                    rnd: random.Random, focus: float, targeted: float, ruin: float,
                    ruin_size: int, size: int, max_work: int | None,
                    work: Work) -> list[list[int]]:
    """:func:`anneal` in windows of ``size`` robots, each step evaluated incrementally
    (see there)."""
    robots = state.in_play()
    count = len(robots)
    lists = [list(x) for x in lists]
    cap = math.inf if max_work is None else max_work
    trace, whole = Trace.build(state, lists)
    work.units += whole.units
    work.evaluations += 1
    cost = plan_cost(whole.makespan, whole.total, count)
    critical = whole.critical
    start = TEMPERATURE * max(whole.makespan - state.now, 1e-6)
    it = 0
    while it < iterations and work.units < cap:
        if focus > 0.0 and critical >= 0 and rnd.random() < focus:
            seed = critical
        else:
            seed = robots[rnd.randrange(len(robots))]
        members = nearest_robots(state, lists, robots, seed, size)
        inside = set(members)
        work.windows += 1
        best_cost, best = cost, {r: list(lists[r]) for r in members}
        for _ in range(min(WINDOW_STEPS, iterations - it)):
            if work.units >= cap:
                break
            temp = start * (1.0 - it / iterations)
            it += 1
            work.steps += 1
            a = pick_source(members, critical if critical in inside else -1, focus, rnd)
            if not lists[a]:
                continue
            undo = _propose(state, lists, trace.finish, members, a, rnd, targeted, ruin,
                            ruin_size)
            if undo is None:
                continue
            delta = trace.evaluate(lists, _changed(lists, undo))
            work.units += delta.units
            work.evaluations += 1
            new = plan_cost(delta.makespan, delta.total, count)
            if new <= cost or (temp > 0 and rnd.random() < math.exp((cost - new) / temp)):
                trace.commit(lists, delta)
                cost, critical = new, delta.critical
                if new < best_cost:
                    best_cost, best = new, {r: list(lists[r]) for r in members}
            else:
                _take_back(lists, undo)
        back = [r for r in members if lists[r] != best[r]]
        if back:  # end the window on the best plan it saw
            for r in back:
                lists[r] = best[r]
            delta = trace.evaluate(lists, back)
            work.units += delta.units
            work.evaluations += 1
            trace.commit(lists, delta)
            cost, critical = plan_cost(delta.makespan, delta.total, count), delta.critical
    return lists
