"""Fast constructions of a plan for :mod:`policies.lookahead` (boards too large for the
rollout of :func:`policies.lookahead.plan.rollout_plan`): the episode simulated in the
planning model under the greedy policy (:func:`greedy_plan`, Algorithm 2's nearest pair
first, as :func:`policies.lookahead.plan.greedy_completion` but in numpy) or under the online
Hungarian's (:func:`hungarian_plan`, the minimum-distance assignment of the free robots at
every event), each claim appended to its robot's list.

Both step event by event (an event: inspections that end within
:data:`~policies.lookahead.plan.TIE` of each other) and match, with numpy, only the pairs an
event can make possible (the robots it frees with the open tasks, the tasks it opens with the
free robots): about P events for P inspections, each costing about robots + tasks, beside
the first event's full matching (measured here at 1,000 robots x 1,000 tasks, 4,000
inspections: see :mod:`baselines.bench.lookahead_scale`).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable

import numpy as np

from ..common.matching import greedy_matching, hungarian_assign
from ..common.snapshot import PRIORITY_EXPONENT
from .plan import TIE, PlanState, too_late

__all__ = ["CONSTRUCTIONS", "SCENARIO_RULES", "greedy_plan", "hungarian_plan", "scenario_plan"]

# a matching rule: (distances (k, c) m, eligible (k, c) bool) -> (k,) column or -1
Match = Callable[[np.ndarray, np.ndarray], np.ndarray]


SMALL = 64  # pairs up to which the greedy matching runs in plain Python (same result)


def _greedy_match(dist: np.ndarray, eligible: np.ndarray) -> np.ndarray:
    """Closest pair first over the eligible pairs (ties: lower row, then lower column)."""
    if dist.size > SMALL:
        return greedy_matching(dist, eligible).assignment
    out = np.full(dist.shape[0], -1, dtype=np.int64)
    pairs = sorted((d, i, c) for (i, c), d, ok in zip(np.ndindex(*dist.shape),
                                                       dist.flat, eligible.flat) if ok)
    used: set[int] = set()
    for _, i, c in pairs:
        if out[i] < 0 and c not in used:
            out[i] = c
            used.add(c)
    return out


def _nearest(d: np.ndarray, ids: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` of ``ids`` (increasing) with the smallest distances ``d`` (m; ties: the
    lower id), in time linear in ``len(ids)``."""
    if len(ids) <= k:
        return ids
    kth = np.partition(d, k - 1)[k - 1]
    below = ids[d < kth]
    return np.concatenate([below, ids[d == kth][:k - len(below)]])


def _simulate(state: PlanState, match: Match) -> list[list[int]]:
    """The plan of the policy whose claims at every event are ``match``'s (see the module
    docstring). After an event's matching no free robot may take an open task (both rules
    match as many pairs as they can), so every pair the next event can make has a robot it
    frees or a task it opens: k = their number bounds the pairs, and each such robot's k
    nearest open tasks and each such task's k nearest free robots hold an optimal matching
    of both rules (a pair outside would leave a nearer candidate unmatched), so the matching
    runs over those candidates only."""
    m, n = state.m, state.n
    inv, dwell = 1.0 / state.speed, state.dwell
    lists: list[list[int]] = [[] for _ in range(m)]
    free = [r for r in range(m) if state.ready[r] < math.inf and state.place[r] >= n]
    # distances from every place a robot can be at (the tasks, then the free robots'
    # positions now) to the tasks, m
    tasks = state.task_dist if state.task_dist is not None else state.dist[:n]
    rows = np.concatenate([np.asarray(tasks, dtype=float).reshape(n, n),
                           np.array([state.dist[n + r] for r in free],
                                    dtype=float).reshape(len(free), n)])
    row_of = {r: n + i for i, r in enumerate(free)}
    ban = np.zeros((m, n), dtype=bool)
    for r in state.in_play():
        if state.banned[r]:
            ban[r, list(state.banned[r])] = True
    need = np.array(state.need, dtype=np.int64)
    held = np.zeros(n, dtype=bool)
    at = np.array([p if p < n else row_of.get(r, 0) for r, p in enumerate(state.place)],
                  dtype=np.int64)  # each robot's row of ``rows``
    cur = state.holding[:]
    for j in cur:
        if j >= 0:
            held[j] = True
    heap = [(t, r) for r, t in enumerate(state.ready) if t < math.inf and cur[r] >= 0]
    heapq.heapify(heap)
    idle = np.zeros(m, dtype=bool)
    freed = [r for r, t in enumerate(state.ready) if t < math.inf and cur[r] < 0]
    opened = np.flatnonzero((need > 0) & ~held)
    t = state.now
    while True:
        idle[freed] = True
        open_ = (need > 0) & ~held
        opened = opened[open_[opened]]
        k = len(freed) + len(opened)  # at most this many pairs: each has one of them
        cand_r = np.zeros(m, dtype=bool)
        cand_c = np.zeros(n, dtype=bool)
        cand_r[freed] = True
        cand_c[opened] = True
        for r in freed:  # its k nearest open tasks it may take (ties: lower task)
            js = np.flatnonzero(open_ & ~ban[r])
            cand_c[_nearest(rows[at[r], js], js, k)] = True
        if len(opened):
            idle_r = np.flatnonzero(idle)
            for j in opened.tolist():  # its k nearest free robots that may take it
                rs = idle_r[~ban[idle_r, j]]
                cand_r[_nearest(rows[at[rs], j], rs, k)] = True
        who, cols = np.flatnonzero(cand_r & idle), np.flatnonzero(cand_c & open_)
        if len(who) and len(cols):
            ok = ~ban[np.ix_(who, cols)]
            dist = rows[np.ix_(at[who], cols)]
            got = match(dist, ok)
            for i in np.flatnonzero(got >= 0).tolist():
                r, j = int(who[i]), int(cols[got[i]])
                need[j] -= 1
                ban[r, j] = True
                held[j] = True
                idle[r] = False
                heapq.heappush(heap, (t + float(dist[i, got[i]]) * inv + dwell, r))
                at[r], cur[r] = j, j
                lists[r].append(j)
        if not heap:
            return lists
        t, r = heapq.heappop(heap)
        freed, released = [], []
        while True:
            released.append(cur[r])
            held[cur[r]] = False
            cur[r] = -1
            freed.append(r)
            if not heap or heap[0][0] > t + TIE:
                break
            t, r = heapq.heappop(heap)
        opened = np.array(released, dtype=np.int64)


def greedy_plan(state: PlanState) -> list[list[int]]:
    """The plan of the greedy policy from ``state``: at every event the free robots and the
    open, unheld tasks each may take matched closest pair first (ties: lower robot, then
    lower task), as :func:`policies.lookahead.plan.greedy_completion` builds it."""
    return _simulate(state, _greedy_match)


def hungarian_plan(state: PlanState) -> list[list[int]]:
    """The plan of the online Hungarian from ``state``: at every event the minimum total
    distance assignment of the free robots to the open, unheld tasks each may take, as many
    robots as possible (:func:`policies.common.matching.hungarian_assign`)."""
    return _simulate(state, hungarian_assign)


# the scenario constructions' pair keys (smaller first): "cost", the greedy allocator's
# objective cost (travel time over the priority to PRIORITY_EXPONENT); "deadline", the
# earliest deadline first (ties: the travel time)
SCENARIO_RULES = ("cost", "deadline")


def scenario_plan(state: PlanState, rule: str = "cost") -> list[list[int]]:
    """A plan for a world with a :attr:`~policies.lookahead.plan.PlanState.scenario` (each
    robot at its speed, priorities, deadlines): the episode simulated event by event, at each
    event the free robots and the open, unheld tasks each may take (and, with hard deadlines,
    could end an inspection of in time, :func:`~policies.lookahead.plan.too_late`) matched
    smallest key first by ``rule`` (:data:`SCENARIO_RULES`; ties: lower robot, then lower
    task). The inspections no robot can do in time go last in the lists of the robots in play
    that may take them, fewest planned first (the plan covers every inspection; the execution
    skips those). Plain Python: for the small boards of the scenario suites."""
    sc = state.scenario
    assert sc is not None
    if rule not in SCENARIO_RULES:
        raise ValueError(f"unknown scenario rule {rule!r}; expected one of "
                         f"{', '.join(SCENARIO_RULES)}")
    m, n, dist, dwell = state.m, state.n, state.dist, state.dwell
    lists: list[list[int]] = [[] for _ in range(m)]
    place, cur, need = state.place[:], state.holding[:], state.need[:]
    taken = [set(b) for b in state.banned]
    held = [False] * n
    for j in cur:
        if j >= 0:
            held[j] = True
    scale = [w ** PRIORITY_EXPONENT for w in sc.weight]
    heap = [(t, r) for r, t in enumerate(state.ready) if t < math.inf and cur[r] >= 0]
    heapq.heapify(heap)
    idle = sorted(r for r, t in enumerate(state.ready) if t < math.inf and cur[r] < 0)
    t = state.now
    while True:
        pairs = []
        for r in idle:
            row = dist[place[r]]
            for j in range(n):
                if need[j] <= 0 or held[j] or j in taken[r] or too_late(sc, r, j, t, row[j],
                                                                         dwell):
                    continue
                travel = row[j] * sc.inv[r]
                key = travel / scale[j] if rule == "cost" else sc.deadline[j]
                pairs.append((key, travel, r, j))
        pairs.sort()
        for _, travel, r, j in pairs:
            if r not in idle or held[j]:
                continue
            idle.remove(r)
            held[j] = True
            need[j] -= 1
            taken[r].add(j)
            place[r] = cur[r] = j
            lists[r].append(j)
            heapq.heappush(heap, (t + travel + dwell, r))
        if not heap:
            break
        t, r = heapq.heappop(heap)
        while True:
            held[cur[r]] = False
            cur[r] = -1
            idle.append(r)
            if not heap or heap[0][0] > t + TIE:
                break
            t, r = heapq.heappop(heap)
        idle.sort()
    playing = state.in_play()
    for j in range(n):
        for _ in range(need[j]):
            able = [r for r in playing if j not in state.banned[r] and j not in lists[r]]
            if not able:
                break
            r = min(able, key=lambda x: (len(lists[x]), x))
            lists[r].append(j)
    return lists


# the fast constructions by name
CONSTRUCTIONS: dict[str, Callable[[PlanState], list[list[int]]]] = {
    "greedy": greedy_plan, "hungarian": hungarian_plan,
}
