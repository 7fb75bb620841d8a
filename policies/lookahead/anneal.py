"""The simulated annealing of :mod:`policies.lookahead`'s plans (:func:`anneal`): its cost (the
planned makespan plus a small share of the mean inspection time, from
:func:`policies.lookahead.plan.execute`), the robot a step takes an inspection from
(:func:`pick_source`), and the changes a step makes: an informed one (best insertion,
:func:`best_insertion`; ruin and recreate, :func:`ruin_recreate`) or a random move or swap
(:func:`_propose`), each taken back when rejected (:func:`_take_back`).
"""

from __future__ import annotations

import math
import random

from .plan import PlanState, execute

__all__ = ["COST_WEIGHT", "TEMPERATURE", "anneal", "best_insertion", "pick_source", "ruin_recreate"]

COST_WEIGHT = 0.02  # weight of the mean planned inspection time beside the makespan
TEMPERATURE = 0.02  # annealing start temperature, as a share of the planned horizon


def _cost(state: PlanState, lists: list[list[int]], robots: int,
          finish: list[float] | None = None) -> tuple[float, float, int]:
    """(cost, makespan s, critical robot) of a plan (``finish``: see :func:`execute`)."""
    if finish is not None:
        finish[:] = [state.now] * len(finish)
    makespan, total, critical = execute(state, lists, finish)
    return makespan + COST_WEIGHT * total / robots, makespan, critical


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
    the detour of inserting ``j`` at the position over the team's speed (ties: lower robot,
    then earlier position); None when no robot may take it."""
    dist, inv, banned, place = state.dist, 1.0 / state.speed, state.banned, state.place
    best: tuple[float, int, int] | None = None
    for b in robots:
        lb = lists[b]
        if b == a or j in banned[b] or j in lb:
            continue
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


# how to take back a rejected annealing step: ("lists", copy of every list) after a ruin,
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
        saved = [list(x) for x in lists]
        if not ruin_recreate(state, lists, finish, robots, a, p, ruin_size, rnd):
            lists[:] = saved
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


def _take_back(lists: list[list[int]], undo: Undo) -> None:
    """Undo the change :func:`_propose` made (``undo`` is what it returned)."""
    if undo[0] == "lists":
        lists[:] = undo[1]
        return
    _, a, p, b, q = undo
    if undo[0] == "move":
        lists[a].insert(p, lists[b].pop(q))
    else:
        lists[a][p], lists[b][q] = lists[b][q], lists[a][p]


def anneal(state: PlanState, lists: list[list[int]], iterations: int,
           rnd: random.Random, focus: float = 0.0, targeted: float = 0.0,
           ruin: float = 0.0, ruin_size: int = 3) -> list[list[int]]:
    """Improve ``lists`` by ``iterations`` steps of simulated annealing; returns the best plan
    seen (``lists`` itself when nothing was better). A step takes one planned inspection:
    with probability ``focus`` (0 to 1) from the current plan's critical robot (the one
    whose inspection ends last), else from a robot drawn uniformly. Then, with probability
    ``ruin`` it takes out that inspection and the ``ruin_size - 1`` nearest others and puts
    each back at its best insertion (:func:`ruin_recreate`); else with probability
    ``targeted`` it moves the inspection to its best insertion in another robot's list
    (:func:`best_insertion`); else it moves it to a random place of any robot's list that
    may take it, or swaps it with one of another robot's. With ``focus``, ``targeted`` and
    ``ruin`` all 0 it draws exactly as before those options existed."""
    robots = [r for r in range(state.m) if state.ready[r] < math.inf]
    if iterations <= 0 or len(robots) == 0 or not any(lists[r] for r in robots):
        return lists
    lists = [list(x) for x in lists]
    track = targeted > 0.0 or ruin > 0.0  # keep the robots' planned finish times
    finish, trial = [state.now] * state.m, [state.now] * state.m
    cost, makespan, critical = _cost(state, lists, len(robots), finish if track else None)
    best_cost, best = cost, [list(x) for x in lists]
    start = TEMPERATURE * max(makespan - state.now, 1e-6)
    for it in range(iterations):
        temp = start * (1.0 - it / iterations)
        a = pick_source(robots, critical, focus, rnd)
        if not lists[a]:
            continue
        undo = _propose(state, lists, finish, robots, a, rnd, targeted, ruin, ruin_size)
        if undo is None:
            continue
        new, _, crit = _cost(state, lists, len(robots), trial if track else None)
        if new <= cost or (temp > 0 and rnd.random() < math.exp((cost - new) / temp)):
            cost, critical = new, crit
            if track:
                finish, trial = trial, finish
            if new < best_cost:
                best_cost, best = new, [list(x) for x in lists]
        else:
            _take_back(lists, undo)
    return best
