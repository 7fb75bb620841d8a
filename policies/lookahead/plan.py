"""The planning model of :mod:`policies.lookahead`, in plain Python lists (fast for the
small boards of the thesis): the planning state read from a decision's board
(:func:`plan_state`, with the distances kept across decisions by :class:`Distances`), a
plan's execution (:func:`execute`) and cost (:func:`plan_cost`), the greedy policy's
completion of an episode (:func:`greedy_completion`), the rollout that builds a plan
(:func:`rollout_plan`) and its work estimate (:func:`rollout_work`). The fast constructions
for large boards are in :mod:`policies.lookahead.build`, the repair in
:mod:`policies.lookahead.repair`, the simulated annealing in :mod:`policies.lookahead.anneal`
and its incremental evaluation in :mod:`policies.lookahead.incremental`. The rules are the
env's ideal mode in the kinematic motion model; see :mod:`policies.lookahead`.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Set as AbstractSet
from dataclasses import dataclass

import numpy as np

from mrta_env import Status

from ..common.snapshot import Snapshot

__all__ = ["COST_WEIGHT", "MISS_HORIZONS", "TIE", "Distances", "PlanState", "Scenario",
           "evaluate", "execute", "greedy_completion", "plan_cost", "plan_state",
           "rollout_plan", "rollout_work", "too_late"]

TIE = 1e-9  # s: events this close count as simultaneous
COST_WEIGHT = 0.02  # weight of the mean planned inspection time beside the makespan
# the cost of a missed task per unit of its weight, in planning horizons (the time from now to
# the latest deadline): far above any completion time, so that a plan missing less weight is
# always preferred (the completion times only order plans that miss the same)
MISS_HORIZONS = 10.0


@dataclass(frozen=True)
class Scenario:
    """What a plan is judged by beyond the thesis's world (issue 34), read from the board and
    the team (``None`` in :attr:`PlanState.scenario`: the thesis's world, the makespan).

    ``objective``: ``"makespan"``, ``"weighted_completion"`` or ``"missed_weighted"``;
    ``inv`` (m,): each robot's seconds per metre (1 / its top speed); ``weight`` (n,): each
    task's priority (1 when the plan is priority-blind); ``deadline`` (n,): each task's
    absolute deadline (s; inf: none, or deadlines ignored); ``left`` (n,): the inspections
    that complete each open task, those under way included (0: not open); ``hard``: a task
    leaves the board at its deadline (``deadlines.expired="remove"``), so a visit whose
    inspection cannot end before it is skipped (:func:`too_late`); ``miss`` (s): the cost of
    missing a task, per unit of weight (:data:`MISS_HORIZONS` planning horizons)."""

    objective: str
    inv: list[float]
    weight: list[float]
    deadline: list[float]
    left: list[int]
    hard: bool
    miss: float

    @property
    def deadlines(self) -> bool:
        """Whether some open task has a deadline."""
        return any(d < math.inf for d, k in zip(self.deadline, self.left) if k > 0)


@dataclass
class PlanState:
    """The planning problem at a decision (m robots, n tasks; Python lists for speed).

    ``dist[p][j]``: metres from place p to task j (places 0..n-1 are the tasks, n + r is
    robot r's position now; only the rows of free robots in play are filled, the others are
    empty lists). ``place[r]``: where robot r is when it is next free, at time ``ready[r]``
    (s; inf for a robot out of play), releasing task ``holding[r]`` (-1: none). ``need[j]``:
    inspections of task j still to plan; ``banned[r]``: tasks robot r may not plan (inspected
    by it, held by it, or all tasks for a robot out of play). ``task_xy``: the tasks'
    positions (n, 2) m, when known (the window choice of :mod:`policies.lookahead.window`
    reads them), ``robot_xy``: the robots' positions now (m, 2) m, ``task_dist``: the
    task rows of ``dist`` as an (n, n) array, when known (read-only), and ``scenario``: the
    speeds, priorities, deadlines and objective a plan is judged by (:class:`Scenario`; None:
    the thesis's world, every robot at ``speed``, the makespan)."""

    now: float
    speed: float
    dwell: float
    dist: list[list[float]]
    place: list[int]
    ready: list[float]
    holding: list[int]
    need: list[int]
    banned: list[AbstractSet[int]]
    task_xy: np.ndarray | None = None
    robot_xy: np.ndarray | None = None
    task_dist: np.ndarray | None = None
    scenario: Scenario | None = None

    @property
    def m(self) -> int:
        """Robots."""
        return len(self.place)

    @property
    def n(self) -> int:
        """Tasks."""
        return len(self.need)

    def planned(self) -> int:
        """Inspections still to plan."""
        return sum(self.need)

    def in_play(self) -> list[int]:
        """The robots in play (``ready < inf``), in index order."""
        return [r for r, t in enumerate(self.ready) if t < math.inf]


class Distances:
    """The distances of :attr:`PlanState.dist`, kept across the decisions of an episode, so
    that a decision costs time in the robots that moved, not in robots x tasks: the task rows
    (n x n, m) are recomputed only for the tasks whose position changed (an arrival), a free
    robot's row (n, m) only when its position changed. Every value is the one a fresh
    ``numpy.hypot`` of the differences gives, bit for bit."""

    def __init__(self) -> None:
        self._xy = np.zeros((0, 2))
        self._rows: list[list[float]] = []
        self._array = np.zeros((0, 0))  # the same distances, as one array
        self._robots: dict[int, tuple[float, float, list[float]]] = {}

    def tasks(self, task_xy: np.ndarray) -> list[list[float]]:
        """The rows ``dist[j]`` of the tasks at ``task_xy`` (n, 2) m (shared: never change
        them)."""
        xy = np.asarray(task_xy, dtype=float)
        old = self._xy
        if xy.shape == old.shape and np.array_equal(xy, old):
            return self._rows
        self._robots = {}
        changed = (np.flatnonzero((xy != old).any(axis=1)).tolist()
                   if xy.shape == old.shape else None)
        if changed is None or 8 * len(changed) > len(xy):
            d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
            self._array = d
            self._rows = d.tolist()
        else:
            rows, d = self._rows, self._array
            for c in changed:
                row = np.hypot(xy[c, 0] - xy[:, 0], xy[c, 1] - xy[:, 1])
                col = np.hypot(xy[:, 0] - xy[c, 0], xy[:, 1] - xy[c, 1])
                d[c, :] = row
                d[:, c] = col
                rows[c] = row.tolist()
                for i, v in enumerate(col.tolist()):
                    rows[i][c] = v
        self._xy = xy.copy()
        return self._rows

    def array(self) -> np.ndarray:
        """The rows of the last :meth:`tasks` as an (n, n) array (m; a read-only view)."""
        view = self._array.view()
        view.flags.writeable = False
        return view

    def robot(self, r: int, xy: np.ndarray) -> list[float]:
        """The row of robot ``r`` at ``xy`` (2,) m to every task of the last :meth:`tasks`."""
        x, y = float(xy[0]), float(xy[1])
        hit = self._robots.get(r)
        if hit is not None and hit[0] == x and hit[1] == y:
            return hit[2]
        t = self._xy
        row = np.hypot(xy[0] - t[:, 0], xy[1] - t[:, 1]).tolist()
        self._robots[r] = (x, y, row)
        return row


def plan_state(snap: Snapshot, speed: float, dwell: float,
               cache: Distances | None = None,
               speeds: np.ndarray | None = None) -> PlanState:
    """The planning problem of a decision point (see :class:`PlanState`); ``cache`` keeps the
    distances between decisions (a fresh one when None); ``speeds`` (m,) m/s: each robot's
    top speed in a team of mixed speeds (None: all at ``speed``)."""
    cache = Distances() if cache is None else cache
    b = snap.board
    m, n = len(snap.agents), len(b.remaining)
    robot_xy = np.asarray(snap.robot_xy, dtype=float)
    task_xy = np.asarray(b.task_xy, dtype=float)
    task_rows = cache.tasks(task_xy)
    status = np.asarray(b.status)
    held = np.where((status == Status.ASSIGNED) | (status == Status.INSPECTING),
                    np.asarray(b.task), -1)
    playing = (status == Status.FREE) & np.asarray(snap.reported) | (held >= 0)
    ready, place, holding = [], [], []
    robot_rows: list[list[float]] = [[]] * m
    for r, (j, plays, st) in enumerate(zip(held.tolist(), playing.tolist(),
                                           status.tolist())):
        if j >= 0:
            left = 0.0
            if st == Status.ASSIGNED:
                left = np.hypot(robot_xy[r, 0] - task_xy[j, 0],
                                robot_xy[r, 1] - task_xy[j, 1]) / (
                                    speed if speeds is None else speeds[r])
            ready.append(b.time + left + dwell)
            place.append(j)
        else:
            ready.append(b.time if plays else math.inf)
            place.append(n + r)
            if plays:
                robot_rows[r] = cache.robot(r, robot_xy[r])
        holding.append(j)
    inspected = np.asarray(b.inspected, dtype=bool)
    open_ = np.asarray(b.on_board, dtype=bool) & ~np.asarray(b.complete, dtype=bool)
    need = np.where(open_, np.asarray(b.remaining) - np.bincount(held[held >= 0], minlength=n),
                    0)
    able = playing[:, None] & ~inspected
    able[np.flatnonzero(held >= 0), held[held >= 0]] = False
    need = np.clip(need, 0, able.sum(axis=0))  # never plan more than the robots left can do
    every = frozenset(range(n))  # a robot out of play may plan nothing
    banned: list[AbstractSet[int]] = [set() if p else every for p in playing.tolist()]
    rows, cols = np.nonzero(inspected & playing[:, None])
    for r, j in zip(rows.tolist(), cols.tolist()):
        banned[r].add(j)  # type: ignore[attr-defined]
    for r, j in enumerate(held.tolist()):
        if j >= 0:
            banned[r].add(j)  # type: ignore[attr-defined]
    return PlanState(now=float(b.time), speed=float(speed), dwell=float(dwell),
                     dist=task_rows + robot_rows, place=place, ready=ready, holding=holding,
                     need=[int(k) for k in need], banned=banned, task_xy=task_xy,
                     robot_xy=robot_xy, task_dist=cache.array())


def _start(state: PlanState, lists: list[list[int]]
           ) -> tuple[list[int], list[int], list[bool], list[tuple[float, float, int]]]:
    """The start of a plan's execution: each robot's place and held task (copies), which
    tasks are held, and the event heap of the robots in play, ``(time s, metres to its first
    planned task or 0, robot)``."""
    dist = state.dist
    place, cur = state.place[:], state.holding[:]
    busy = [False] * state.n
    for j in cur:
        if j >= 0:
            busy[j] = True
    heap = []
    for r, t in enumerate(state.ready):
        if t < math.inf:
            first = dist[place[r]][lists[r][0]] if cur[r] < 0 and lists[r] else 0.0
            heap.append((t, first, r))
    heapq.heapify(heap)
    return place, cur, busy, heap


def execute(state: PlanState, lists: list[list[int]],
            finish: list[float] | None = None) -> tuple[float, float, int]:
    """Execute ``lists`` (one ordered task list per robot) in the planning model from
    ``state``; returns ``(makespan, sum of inspection times, critical robot)``: times in s,
    the critical robot the one whose inspection ends last (the first to reach the makespan;
    -1 when nothing is inspected). A free robot claims its next task when nobody holds it,
    else waits for it; robots waiting for one task: the nearer claims it (ties: lower
    index). With ``finish`` (one number per robot), writes there each robot's last
    inspection end (s; ``now`` for a robot with none). With a :attr:`PlanState.scenario`
    the execution is :func:`evaluate`'s (each robot at its speed, late visits skipped)."""
    if state.scenario is not None:
        return _execute_scenario(state, lists, finish)[1:]
    dist, inv, dwell = state.dist, 1.0 / state.speed, state.dwell
    place, cur, busy, heap = _start(state, lists)
    waiting: dict[int, list[int]] = {}
    nxt = [0] * len(place)
    makespan, total, critical = state.now, 0.0, -1
    while heap:
        t, _, r = heapq.heappop(heap)
        j = cur[r]
        if j >= 0:
            total += t
            if finish is not None:
                finish[r] = t
            if t > makespan:
                makespan, critical = t, r
            busy[j] = False
            cur[r] = -1
            queue = waiting.get(j)
            if queue:
                q = min(queue, key=lambda k: (dist[place[k]][j], k))
                queue.remove(q)
                busy[j] = True
                cur[q] = j
                heapq.heappush(heap, (t + dist[place[q]][j] * inv + dwell, 0.0, q))
                place[q] = j
        i = nxt[r]
        if i < len(lists[r]):
            k = lists[r][i]
            nxt[r] = i + 1
            if busy[k]:
                waiting.setdefault(k, []).append(r)
            else:
                busy[k] = True
                cur[r] = k
                heapq.heappush(heap, (t + dist[place[r]][k] * inv + dwell, 0.0, r))
                place[r] = k
    return makespan, total, critical


def plan_cost(makespan: float, total: float, robots: int) -> float:
    """A plan's annealing cost (s): its makespan plus :data:`COST_WEIGHT` x the mean
    inspection end over the ``robots`` in play (``total``: the sum of inspection ends, s)."""
    return makespan + COST_WEIGHT * total / robots


def evaluate(state: PlanState, lists: list[list[int]], robots: int,
             finish: list[float] | None = None) -> tuple[float, float, int]:
    """``(cost, makespan s, critical robot)`` of a plan executed from ``state`` (``robots``:
    how many are in play; ``finish``: see :func:`execute`). In the thesis's world
    (``state.scenario`` None) the cost is :func:`plan_cost` of :func:`execute`'s makespan, as
    ever; with a :class:`Scenario` it is the objective's (see :func:`_execute_scenario`)."""
    if state.scenario is None:
        makespan, total, critical = execute(state, lists, finish)
        return plan_cost(makespan, total, robots), makespan, critical
    cost, makespan, _, critical = _execute_scenario(state, lists, finish)
    return cost, makespan, critical


def too_late(sc: Scenario, r: int, j: int, t: float, metres: float, dwell: float) -> bool:
    """Whether robot ``r``, leaving at ``t`` (s) for task ``j`` ``metres`` away, could not end
    its inspection before the task's deadline (only when tasks leave the board at it)."""
    return sc.hard and t + metres * sc.inv[r] + dwell >= sc.deadline[j] - TIE


def _execute_scenario(state: PlanState, lists: list[list[int]],
                      finish: list[float] | None = None) -> tuple[float, float, float, int]:
    """:func:`execute` judged by ``state.scenario``: returns ``(cost, makespan s, sum of
    inspection ends s, critical robot)``. Each robot drives at its own speed; with hard
    deadlines a robot skips a planned visit it could not end before the task's deadline
    (:func:`too_late`: it goes on to its next task at once, the task is not worth its time),
    and an inspection under way that ends at or after it is lost. A task completes when
    ``left`` inspections ended (in time). Cost (s), with W the open tasks' weight: under
    ``"makespan"`` :func:`plan_cost` plus ``miss`` x the weight missed / W; under the other
    objectives the weighted mean over the open tasks of their completion time from now,
    a missed task counting ``miss`` (missed: not completed, or, with soft deadlines,
    completed at or after its deadline)."""
    sc = state.scenario
    assert sc is not None
    dist, inv, dwell, dl = state.dist, sc.inv, state.dwell, sc.deadline
    n = state.n
    place, cur, busy, heap = _start(state, lists)
    done, end = [0] * n, [math.inf] * n
    waiting: dict[int, list[int]] = {}
    nxt = [0] * len(place)
    makespan, total, critical = state.now, 0.0, -1
    while heap:
        t, _, r = heapq.heappop(heap)
        j = cur[r]
        if j >= 0:
            busy[j] = False
            cur[r] = -1
            if not (sc.hard and t >= dl[j] - TIE):
                total += t
                done[j] += 1
                if done[j] == sc.left[j]:
                    end[j] = t
                if finish is not None:
                    finish[r] = t
                if t > makespan:
                    makespan, critical = t, r
            queue = waiting.get(j)
            while queue:  # the nearest waiter that can still make it claims the task
                q = min(queue, key=lambda k: (dist[place[k]][j], k))
                queue.remove(q)
                if too_late(sc, q, j, t, dist[place[q]][j], dwell):
                    heapq.heappush(heap, (t, 0.0, q))  # q goes on with its list
                    continue
                busy[j] = True
                cur[q] = j
                heapq.heappush(heap, (t + dist[place[q]][j] * inv[q] + dwell, 0.0, q))
                place[q] = j
                break
        mine = lists[r]
        while nxt[r] < len(mine):
            k = mine[nxt[r]]
            nxt[r] += 1
            if busy[k]:
                waiting.setdefault(k, []).append(r)
                break
            if too_late(sc, r, k, t, dist[place[r]][k], dwell):
                continue
            busy[k] = True
            cur[r] = k
            heapq.heappush(heap, (t + dist[place[r]][k] * inv[r] + dwell, 0.0, r))
            place[r] = k
            break
    weight = total_weight = missed = 0.0
    for j, k in enumerate(sc.left):
        if k <= 0:
            continue
        w = sc.weight[j]
        total_weight += w
        if end[j] == math.inf or (not sc.hard and end[j] >= dl[j] - TIE):
            missed += w
        if end[j] == math.inf:
            weight += w * sc.miss
        else:
            weight += w * (end[j] - state.now)
    total_weight = max(total_weight, 1e-12)
    if sc.objective == "makespan":
        playing = max(1, len(state.in_play()))
        cost = plan_cost(makespan, total, playing) + sc.miss * missed / total_weight
    elif sc.objective == "missed_weighted":
        cost = (sc.miss * missed + weight) / total_weight
    else:
        cost = weight / total_weight
    return cost, makespan, total, critical


def greedy_completion(state: PlanState, lists: list[list[int]] | None = None,
                      waits: tuple[int, ...] = ()) -> tuple[float, float]:
    """The rest of the episode under the greedy policy (at every event, the free robots and
    the open tasks matched closest pair first), from ``state``; the robots in ``waits``
    (free now) sit out until the next event. Returns ``(makespan, sum of inspection times)``
    (inf when a robot waits for an event that never comes); appends the claims to
    ``lists`` when given."""
    dist, inv, dwell = state.dist, 1.0 / state.speed, state.dwell
    place, cur, need = state.place[:], state.holding[:], state.need[:]
    banned = state.banned
    taken: list[set[int]] = [set() for _ in place]
    held = [False] * state.n
    for j in cur:
        if j >= 0:
            held[j] = True
    heap = [(t, r) for r, t in enumerate(state.ready) if t < math.inf and cur[r] >= 0]
    heapq.heapify(heap)
    idle = {r for r, t in enumerate(state.ready) if t < math.inf and cur[r] < 0
            and r not in waits}
    sitting = list(waits)
    left = sum(need)
    t = state.now
    makespan, total = state.now, 0.0
    while True:
        if idle and left > 0:
            for d, r, j in _closest_pairs(dist, banned, idle, place, need, held, taken):
                need[j] -= 1
                left -= 1
                taken[r].add(j)
                place[r], cur[r] = j, j
                heapq.heappush(heap, (t + d * inv + dwell, r))
                if lists is not None:
                    lists[r].append(j)
                idle.discard(r)
        if sitting:
            if not heap:
                return math.inf, math.inf
            idle.update(sitting)
            sitting = []
        if not heap:
            return makespan, total
        t, r = heapq.heappop(heap)
        while True:
            held[cur[r]] = False
            cur[r] = -1
            total += t
            makespan = max(makespan, t)
            idle.add(r)
            if not heap or heap[0][0] > t + TIE:
                break
            t, r = heapq.heappop(heap)


def _closest_pairs(dist: list[list[float]], banned: list[set[int]], idle: set[int],
                   place: list[int], need: list[int], held: list[bool],
                   taken: list[set[int]]) -> list[tuple[float, int, int]]:
    """The free robots ``idle`` and the open tasks matched closest pair first (ties: lower
    robot, then lower task): ``(metres, robot, task)`` per claim, in claim order. Marks the
    claimed tasks in ``held``."""
    pairs = []
    for r in idle:
        row, ban, mine = dist[place[r]], banned[r], taken[r]
        pairs += [(row[j], r, j) for j in range(len(need))
                  if need[j] > 0 and not held[j] and j not in ban and j not in mine]
    pairs.sort()
    used: set[int] = set()
    claims = []
    for d, r, j in pairs:
        if r in used or held[j]:
            continue
        used.add(r)
        held[j] = True
        claims.append((d, r, j))
    return claims


def _claim(state: PlanState, r: int, j: int, t: float) -> None:
    """Robot r (free at t) claims task j in ``state`` (in place)."""
    state.ready[r] = t + state.dist[state.place[r]][j] / state.speed + state.dwell
    state.place[r], state.holding[r] = j, j
    state.need[j] -= 1
    state.banned[r] = state.banned[r] | {j}


def _copy(state: PlanState) -> PlanState:
    return PlanState(state.now, state.speed, state.dwell, state.dist, state.place[:],
                     state.ready[:], state.holding[:], state.need[:], list(state.banned),
                     state.task_xy, state.robot_xy, state.task_dist, state.scenario)


def rollout_work(state: PlanState, candidates: int) -> int:
    """The rollout's work (:func:`rollout_plan`), estimated in distance comparisons:
    ``(candidates + 1) x P^2 x n`` for P inspections to plan and n task slots (each of the P
    claims tries ``candidates + 1`` choices, each a greedy completion of up to P claims that
    scans the n tasks). Measured here at about 0.3 to 0.6 us per comparison (the thesis's
    largest board, 120 inspections x 24 tasks, 1.7e6: 0.5 to 0.7 s)."""
    p = state.planned()
    return (candidates + 1) * p * p * state.n


def rollout_plan(state: PlanState, candidates: int) -> list[list[int]]:
    """A plan built event by event: each free robot (in index order, the choices of those
    before it fixed) takes, among its ``candidates`` nearest claimable tasks and waiting,
    the choice whose greedy completion (:func:`greedy_completion`) has the lowest makespan
    (ties: lower sum of inspection times, then lower task id, waiting last)."""
    s = _copy(state)
    m, n = s.m, s.n
    lists: list[list[int]] = [[] for _ in range(m)]
    t = s.now
    while s.planned() > 0:
        free = [r for r in range(m) if s.ready[r] <= t + TIE and s.holding[r] < 0]
        waits: list[int] = []
        for r in free:
            row = s.dist[s.place[r]]
            held = {j for j in s.holding if j >= 0}
            options = sorted((row[j], j) for j in range(n) if s.need[j] > 0
                             and j not in held and j not in s.banned[r])
            if not options:
                waits.append(r)
                continue
            best: tuple[tuple[float, float, int], int] | None = None
            for _, c in [*options[:candidates], (0.0, -1)]:
                trial = _copy(s)
                trial.now = t
                if c >= 0:
                    _claim(trial, r, c, t)
                else:
                    trial.ready[r] = t
                sit = (*waits, r) if c < 0 else tuple(waits)
                # the robots after r in this event are free: greedy places them
                makespan, total = greedy_completion(trial, waits=sit)
                key = (makespan, total, c if c >= 0 else n)
                if best is None or key < best[0]:
                    best = (key, c)
            assert best is not None
            if best[1] >= 0:
                _claim(s, r, best[1], t)
                lists[r].append(best[1])
            else:
                waits.append(r)
        busy = [s.ready[r] for r in range(m) if s.holding[r] >= 0]
        if not busy:
            break  # nothing can be claimed and nobody works: the rest cannot be planned
        t = min(busy)
        for r in range(m):
            if s.holding[r] >= 0 and s.ready[r] <= t + TIE:
                s.holding[r] = -1
        for r in waits:
            s.ready[r] = t
    return lists
