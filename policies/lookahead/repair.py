"""Plan repair for :mod:`policies.lookahead`: the previous decision's plan made valid for the
board of this one (:func:`repair_plan`), instead of a new plan from scratch.

A plan is valid for a :class:`~policies.lookahead.plan.PlanState` when every robot out of
play has an empty list, no list holds a task twice or a task its robot may not plan
(``banned``), and every task ``j`` is planned exactly ``need[j]`` times (so each remaining
inspection once, by distinct robots). The repair, in order:

1. **drop** from each list what was done or may no longer be planned: tasks with nothing left
   to plan (complete, or their last inspections under way), tasks the robot has inspected or
   holds, repeats; the whole list of a robot out of play (a lost robot: its tasks go back to
   step 3);
2. **trim** a task planned more often than it needs (an inspection done by another robot
   than planned, a refused claim that another robot made good): the occurrences latest in
   their lists go (ties: the higher robot);
3. **insert** each inspection still missing (a new task, a lost robot's list, a claim that
   was refused), task by task in index order, at its cheapest insertion
   (:func:`policies.lookahead.anneal.best_insertion`: the robot and place where the
   estimate of its end, the robot's planned finish plus the dwell and the detour, is
   earliest), the estimates updated after each.

Its work: one plan simulation (P inspections) plus one insertion search (P places) per
missing inspection.
"""

from __future__ import annotations

import math

from .anneal import best_insertion
from .plan import PlanState, execute

__all__ = ["is_valid", "repair_plan"]


def is_valid(state: PlanState, lists: list[list[int]]) -> bool:
    """Whether ``lists`` is a valid plan for ``state`` (see the module docstring)."""
    if len(lists) != state.m:
        return False
    count = [0] * state.n
    for r, mine in enumerate(lists):
        if mine and state.ready[r] == math.inf:
            return False
        if len(set(mine)) != len(mine) or any(j in state.banned[r] for j in mine):
            return False
        for j in mine:
            count[j] += 1
    return count == state.need


def repair_plan(state: PlanState, lists: list[list[int]] | None
                ) -> tuple[list[list[int]], int, int]:
    """``lists`` (the previous plan, less the claims made since; None: no plan) made valid
    for ``state`` (see the module docstring); returns ``(plan, dropped, inserted)``: the
    repaired plan (new lists; ``lists`` is not changed), how many planned inspections the
    trim and a lost robot's list removed (step 1's tasks done are not counted) and how many
    were inserted. ``(plan, 0, 0)``: the previous plan still covered the board exactly."""
    m, n = state.m, state.n
    old = lists if lists is not None and len(lists) == m else [[] for _ in range(m)]
    out: list[list[int]] = []
    count = [0] * n
    dropped = 0
    for r in range(m):
        if state.ready[r] == math.inf:
            dropped += sum(1 for j in old[r] if state.need[j] > 0)
            out.append([])
            continue
        ban, seen, mine = state.banned[r], set(), []
        for j in old[r]:
            if state.need[j] > 0 and j not in ban and j not in seen:
                seen.add(j)
                mine.append(j)
                count[j] += 1
        out.append(mine)
    surplus = [j for j in range(n) if count[j] > state.need[j]]
    for j in surplus:
        spots = sorted(((i, r) for r in range(m) for i, k in enumerate(out[r]) if k == j),
                       reverse=True)
        for i, r in spots[:count[j] - state.need[j]]:
            del out[r][i]
            dropped += 1
        count[j] = state.need[j]
    missing = [(j, state.need[j] - count[j]) for j in range(n) if count[j] < state.need[j]]
    inserted = 0
    if missing:
        finish = [state.now] * m
        execute(state, out, finish)
        robots = state.in_play()
        for j, k in missing:
            for _ in range(k):
                spot = best_insertion(state, out, finish, robots, -1, j)
                if spot is None:  # cannot happen: need is capped at the robots able to
                    break  # take the task, and one of them does not plan it yet
                key, b, q = spot
                out[b].insert(q, j)
                finish[b] = key
                inserted += 1
    return out, dropped, inserted
