"""Incremental evaluation of a plan change for :mod:`policies.lookahead`'s annealing of large
plans: the new plan's execution is computed from the recorded execution of the old one
(a :class:`Trace`), re-simulating only what the change touches, so that a step's cost grows
with the change's consequences, not with the whole plan. The result is exact: the times
of :func:`policies.lookahead.plan.execute`, bit for bit (the sum of inspection ends up to
the rounding of a sum taken in another order).

**Why it works.** In the planning model robots see each other only through tasks, at three
kinds of moment: when a robot tries its next task (is it held?), when a task it waits for is
released (does it win, the nearest waiter?), and when a waiter wins. A robot whose list did
not change does what it did in the recorded execution for as long as everything it sees is
as recorded. So the new execution is simulated event by event (events ordered as
``execute`` orders them: time, then the first leg at the start, then the robot) with:

* **dirty** robots, simulated as ``execute`` does: the robots whose list changed, from the
  event where they reach the first changed entry; and every robot that sees something
  other than recorded, from that moment;
* **active** tasks, whose history may differ from the recorded one: a task a dirty robot
  tries, and the task of every recorded occupation of a dirty robot that no longer happens
  (from the moment it would have begun). An active task's state at activation is the
  recorded one (its holder and waiters then), and from then on the recorded tries,
  releases and claims of the clean robots on it are replayed as events and checked;
* **clean** robots everywhere else: their recorded occupations stand, never simulated.

A clean robot turns dirty when, on an active task, its try finds the task held where it was
free (or free where it was held), or a release is won by it where it was not recorded to win
(or its recorded claim does not come). Then it is simulated from that moment, and the tasks
of its later recorded occupations become active at those occupations' starts.

The work unit is :mod:`policies.lookahead.anneal`'s: an evaluation costs the occupations it
simulates or replays (the dirty robots' and the active tasks'), against P for a whole plan
of P inspections. Measured on random boards for the annealing's moves: a move changes 7 to
12 % of the occupations at 50 to 100 robots, and its evaluation costs about a third of P in
units there (the active tasks' replays included; 0.13 to 0.3 ms against 0.5 ms for a whole
simulation at 100 robots x 100 tasks), about 72 units of 4,000 at 1,000 robots x 1,000
tasks (0.2 to 0.5 ms against 9 to 13 ms).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .plan import PlanState

__all__ = ["Delta", "Trace", "nearest_robots"]

# an occupation of a task by a robot: (task, try time s, first leg of the try's event (0.0
# except a free robot's first try), claim time s, claimed at the release of robot (-1: at the
# try; -2: held at the decision), end of its inspection s, place it set out from)
Occupation = tuple[int, float, float, float, int, float, int]
Key = tuple[float, float, int]  # an event's order: (time s, first leg m, robot)
_BEFORE = -math.inf  # the time of the key of a hold under way at the decision

# event kinds of the incremental simulation, in their order within one key: a task's
# activation; a clean holder's recorded release (a: the task) or a dirty robot's event (a:
# -1); a clean robot's recorded try (a: the task, b: the occupation) or a changed robot
# reaching its first changed entry (b: -1 - entry); a clean waiter's recorded claim, checked
# (a: the task, b: the waiter)
_ACT, _REL, _TRY, _CHK = 0, 1, 2, 3


def _try_key(o: Occupation, r: int) -> Key:
    return (_BEFORE, 0.0, r) if o[4] == -2 else (o[1], o[2], r)


def _claim_key(o: Occupation, r: int) -> Key:
    if o[4] == -2:
        return (_BEFORE, 0.0, r)
    return (o[1], o[2], r) if o[4] == -1 else (o[3], 0.0, o[4])


@dataclass
class Delta:
    """A change's new execution (:meth:`Trace.evaluate`): ``makespan`` (s), ``total`` (sum
    of inspection ends, s), ``critical`` (the robot with the latest last inspection end,
    ties: the lower index; -1: none), ``occ`` (the new occupations of every robot whose
    execution changed) and ``units`` (occupations simulated or replayed)."""

    makespan: float
    total: float
    critical: int
    occ: dict[int, list[Occupation]]
    units: int


class Trace:
    """The recorded execution of a plan (:meth:`build`), evaluated against changes
    (:meth:`evaluate`) and updated to an accepted one (:meth:`commit`)."""

    def __init__(self, state: PlanState) -> None:
        self.state = state
        self.lists: list[list[int]] = [[] for _ in range(state.m)]
        self.occ: list[list[Occupation]] = [[] for _ in range(state.m)]
        self.finish = [state.now] * state.m
        self.tot = [0.0] * state.m
        self.prefix: list[list[float]] = [[0.0] for _ in range(state.m)]  # sums of ends
        self.total = 0.0
        self.by_task: list[list[tuple[int, int]]] = [[] for _ in range(state.n)]
        self.offset = [1 if h >= 0 and t < math.inf else 0
                       for h, t in zip(state.holding, state.ready)]
        self.play = state.in_play()

    @classmethod
    def build(cls, state: PlanState, lists: list[list[int]]) -> tuple[Trace, Delta]:
        """The trace of ``lists`` by a whole simulation, and that simulation as a
        :class:`Delta` (every robot in play)."""
        trace = cls(state)
        delta = _record(state, lists)
        trace.commit(lists, delta)
        return trace, delta

    def commit(self, lists: list[list[int]], delta: Delta) -> None:
        """Make ``delta`` (an evaluation of ``lists``) the recorded execution."""
        changed = delta.occ
        touched = {o[0] for r in changed for o in self.occ[r]}
        added: dict[int, list[tuple[int, int]]] = {}
        for r, occ in changed.items():
            self.lists[r] = list(lists[r])
            self.occ[r] = occ
            self.finish[r] = occ[-1][5] if occ else self.state.now
            acc, sums = 0.0, [0.0]
            for o in occ:
                acc += o[5]
                sums.append(acc)
            self.prefix[r] = sums
            self.tot[r] = acc
            for i, o in enumerate(occ):
                added.setdefault(o[0], []).append((r, i))
        touched.update(added)
        for k in touched:  # (in no particular order: the activation reads them all)
            rows = [(r, i) for r, i in self.by_task[k] if r not in changed]
            rows += added.get(k, [])
            self.by_task[k] = rows
        self.total = math.fsum(self.tot)  # exact: no drift over many commits

    def evaluate(self, lists: list[list[int]], changed: Iterable[int],
                 whole: bool = False) -> Delta:
        """The execution of ``lists``, which differ from the recorded lists only for the
        robots ``changed`` (see the module docstring); ``whole``: simulate every robot in
        ``changed`` from the start, ignoring the record (how :meth:`build` runs)."""
        return _Run(self, lists, whole).run(changed)


class _Run:
    """One incremental simulation (:meth:`Trace.evaluate`; see the module docstring)."""

    def __init__(self, trace: Trace, lists: list[list[int]], whole: bool) -> None:
        self.t = trace
        self.s = trace.state
        self.lists = lists
        self.whole = whole
        n = self.s.n
        self.heap: list[tuple[float, float, int, int, int, int, int]] = []
        self.seq = 0
        self.active = [whole] * n
        self.holder = [-1] * n
        self.queue: dict[int, list[int]] = {}
        self.dirty: set[int] = set()
        self.expect: dict[int, tuple[Key, int]] = {}  # clean waiter -> (claim key, occ index)
        self.place: dict[int, int] = {}
        self.cur: dict[int, int] = {}
        self.nxt: dict[int, int] = {}
        self.pending: dict[int, tuple[float, float]] = {}  # a dirty waiter's try: (s, first)
        self.new: dict[int, list[Occupation]] = {}
        self.sums: dict[int, float] = {}  # each dirty robot's sum of inspection ends, s
        self.units = 0

    def push(self, key: Key, kind: int, a: int = 0, b: int = 0) -> None:
        self.seq += 1
        heapq.heappush(self.heap, (key[0], key[1], key[2], kind, self.seq, a, b))

    # -- robots turning dirty ----------------------------------------------------------------
    def start(self, r: int) -> None:
        """Robot r, whose list changed: dirty from the decision when its first entry
        changed (or ``whole``), else from the event where it reaches its first changed
        entry (a divergence event there, unless it turns dirty before)."""
        t, s = self.t, self.s
        old, new = t.lists[r], self.lists[r]
        i = 0
        if not self.whole:
            while i < len(old) and i < len(new) and old[i] == new[i]:
                i += 1
        oi = i + t.offset[r]  # the first recorded occupation that may change
        if oi > 0 and not self.whole:
            self.push((t.occ[r][oi - 1][5], 0.0, r), _TRY, 0, -1 - i)
            return
        self.dirty.add(r)
        self.mark(r, 0)
        self.place[r], self.nxt[r] = s.place[r], 0
        h = s.holding[r]
        if h >= 0:
            self.cur[r] = h
            self.holder[h] = r
            self.new[r] = [(h, _BEFORE, 0.0, _BEFORE, -2, s.ready[r], h)]
            self.sums[r] = 0.0 + s.ready[r]
            self.push((s.ready[r], 0.0, r), _REL, -1)
        else:
            self.cur[r] = -1
            self.new[r] = []
            self.sums[r] = 0.0
            first = s.dist[s.place[r]][new[0]] if new else 0.0
            self.push((s.ready[r], first, r), _REL, -1)

    def diverge(self, key: Key, r: int, i: int) -> None:
        """Clean robot r reaches its first changed entry ``i`` at ``key`` (its recorded
        release of the entry before): dirty from here, it tries its new entry."""
        oi = i + self.t.offset[r]
        last = self.t.occ[r][oi - 1]
        self.dirty.add(r)
        self.new[r] = self.t.occ[r][:oi]
        self.sums[r] = self.t.prefix[r][oi]
        self.place[r], self.cur[r], self.nxt[r] = last[0], -1, i
        self.mark(r, oi)
        self.try_next(r, key)

    def mark(self, r: int, oi: int) -> None:
        """Robot r's recorded occupations from ``oi`` on no longer happen: their tasks
        become active at their starts."""
        if self.whole:
            return
        for o in self.t.occ[r][oi:]:
            if not self.active[o[0]]:
                self.push(_try_key(o, r), _ACT, o[0])

    def convert(self, r: int, oi: int) -> None:
        """Clean robot r turns dirty at its recorded occupation ``oi`` (its try of that
        occupation's task, or its wait for it)."""
        o = self.t.occ[r][oi]
        self.dirty.add(r)
        self.new[r] = self.t.occ[r][:oi]
        self.sums[r] = self.t.prefix[r][oi]
        self.place[r], self.cur[r] = o[6], -1
        self.nxt[r] = oi - self.t.offset[r] + 1
        self.pending[r] = (o[1], o[2])
        self.expect.pop(r, None)
        self.mark(r, oi + 1)

    # -- dirty robots ------------------------------------------------------------------------
    def claim(self, r: int, k: int, t: float, by: int) -> None:
        """Dirty robot r claims task k at t (at the release of robot ``by``; -1: at its
        try)."""
        s = self.s
        start, first = self.pending.pop(r)
        origin = self.place[r]
        end = t + s.dist[origin][k] * (1.0 / s.speed) + s.dwell
        self.holder[k] = r
        self.cur[r] = k
        self.place[r] = k
        self.new[r].append((k, start, first, t, by, end, origin))
        self.sums[r] += end
        self.units += 1
        self.push((end, 0.0, r), _REL, -1)

    def bot(self, key: Key) -> None:
        """Dirty robot ``key[2]``'s event: release its task, try its next one."""
        r = key[2]
        j = self.cur[r]
        if j >= 0:
            self.cur[r] = -1
            self.release(j, key[0], r)
        self.try_next(r, key)

    def try_next(self, r: int, key: Key) -> None:
        """Dirty robot r, free at ``key``, tries the next entry of its list."""
        mine = self.lists[r]
        i = self.nxt[r]
        if i >= len(mine):
            return
        k = mine[i]
        self.nxt[r] = i + 1
        if not self.active[k]:
            self.activate(k, key)
        self.pending[r] = (key[0], key[1])
        if self.holder[k] < 0:
            self.claim(r, k, key[0], -1)
        else:
            self.queue.setdefault(k, []).append(r)

    # -- tasks -------------------------------------------------------------------------------
    def release(self, k: int, t: float, h: int) -> None:
        """Task k released at t by robot h: the nearest waiter claims it."""
        self.holder[k] = -1
        queue = self.queue.get(k)
        if not queue:
            return
        dist = self.s.dist
        w = min(queue, key=lambda q: (dist[self.origin(q)][k], q))
        queue.remove(w)
        if w not in self.dirty:
            want, oi = self.expect[w]
            if want == (t, 0.0, h):  # as recorded
                del self.expect[w]
                self.holder[k] = w
                self.units += 1
                self.push((self.t.occ[w][oi][5], 0.0, w), _REL, k)
                return
            self.convert(w, oi)
        self.claim(w, k, t, h)

    def origin(self, q: int) -> int:
        """Where waiter q waits: its place (dirty) or its recorded occupation's origin."""
        if q in self.dirty:
            return self.place[q]
        return self.t.occ[q][self.expect[q][1]][6]

    def activate(self, k: int, key: Key) -> None:
        """Task k's history may differ from ``key`` on: its recorded state just before
        ``key`` (holder, waiters), and its clean robots' later recorded tries as events."""
        if self.active[k]:
            return
        self.active[k] = True
        t = self.t
        for r, oi in t.by_task[k]:
            if r in self.dirty:
                continue  # its past on k is over; its later occupations no longer happen
            o = t.occ[r][oi]
            end: Key = (o[5], 0.0, r)
            if end < key:
                continue
            ck = _claim_key(o, r)
            self.units += 1
            if ck < key:
                self.holder[k] = r
                self.push(end, _REL, k)
            elif _try_key(o, r) < key:
                self.queue.setdefault(k, []).append(r)
                self.expect[r] = (ck, oi)
                self.push(ck, _CHK, k, r)
            else:
                self.push(_try_key(o, r), _TRY, k, oi)

    def replay_try(self, key: Key, k: int, oi: int) -> None:
        """Clean robot ``key[2]``'s recorded try of active task k (occupation ``oi``)."""
        r = key[2]
        o = self.t.occ[r][oi]
        immediate = o[4] == -1
        free = self.holder[k] < 0
        if free and immediate:  # as recorded
            self.holder[k] = r
            self.push((o[5], 0.0, r), _REL, k)
        elif not free and not immediate:  # waits, as recorded
            ck = _claim_key(o, r)
            self.queue.setdefault(k, []).append(r)
            self.expect[r] = (ck, oi)
            self.push(ck, _CHK, k, r)
        else:
            self.convert(r, oi)
            if free:
                self.claim(r, k, key[0], -1)
            else:
                self.queue.setdefault(k, []).append(r)

    # -- the run -----------------------------------------------------------------------------
    def run(self, changed: Iterable[int]) -> Delta:
        for r in sorted(set(changed)):
            if self.s.ready[r] < math.inf:
                self.start(r)
        heap = self.heap
        while heap:
            t, f, r, kind, _, a, b = heapq.heappop(heap)
            if kind == _ACT:
                self.activate(a, (t, f, r))
            elif kind == _REL:
                if a < 0:
                    self.bot((t, f, r))
                else:
                    self.units += 1
                    self.release(a, t, r)
            elif kind == _TRY:
                if r in self.dirty:
                    continue  # a try of a robot now simulated, or its divergence
                if b < 0:
                    self.diverge((t, f, r), r, -b - 1)
                else:
                    self.units += 1
                    self.replay_try((t, f, r), a, b)
            elif b not in self.dirty and b in self.expect and self.expect[b][0] == (t, f, r):
                self.convert(b, self.expect[b][1])  # the recorded claim did not come
        return self.result()

    def result(self) -> Delta:
        t, s = self.t, self.s
        finish = t.finish[:]  # robots out of play stay at now
        total = t.total
        for r, occ in self.new.items():
            finish[r] = occ[-1][5] if occ else s.now
            total += self.sums[r] - t.tot[r]
        makespan = max(finish, default=s.now)
        critical = finish.index(makespan) if makespan > s.now else -1
        return Delta(max(makespan, s.now), total, critical, dict(self.new), self.units)


def _record(state: PlanState, lists: list[list[int]]) -> Delta:
    """The whole execution of ``lists`` with every occupation recorded: the event loop of
    :func:`policies.lookahead.plan.execute`, step for step (what
    ``Trace.evaluate(lists, robots, whole=True)`` also gives, faster)."""
    dist, inv, dwell, now = state.dist, 1.0 / state.speed, state.dwell, state.now
    place = state.place[:]
    cur = state.holding[:]
    busy = [False] * state.n
    play = state.in_play()
    occ: dict[int, list[Occupation]] = {r: [] for r in play}
    nxt = [0] * state.m
    pending: dict[int, tuple[float, float]] = {}
    heap = []
    for r in play:
        mine = lists[r]
        if cur[r] >= 0:
            busy[cur[r]] = True
            occ[r].append((cur[r], _BEFORE, 0.0, _BEFORE, -2, state.ready[r], cur[r]))
        first = dist[place[r]][mine[0]] if cur[r] < 0 and mine else 0.0
        heap.append((state.ready[r], first, r))
    heapq.heapify(heap)
    waiting: dict[int, list[int]] = {}
    units = 0
    while heap:
        t, f, r = heapq.heappop(heap)
        j = cur[r]
        if j >= 0:
            busy[j] = False
            cur[r] = -1
            queue = waiting.get(j)
            if queue:
                q = min(queue, key=lambda k: (dist[place[k]][j], k))
                queue.remove(q)
                busy[j] = True
                cur[q] = j
                end = t + dist[place[q]][j] * inv + dwell
                heapq.heappush(heap, (end, 0.0, q))
                start, first = pending.pop(q)
                occ[q].append((j, start, first, t, r, end, place[q]))
                place[q] = j
        mine = lists[r]
        i = nxt[r]
        if i < len(mine):
            k = mine[i]
            nxt[r] = i + 1
            if busy[k]:
                waiting.setdefault(k, []).append(r)
                pending[r] = (t, f)
            else:
                busy[k] = True
                cur[r] = k
                end = t + dist[place[r]][k] * inv + dwell
                heapq.heappush(heap, (end, 0.0, r))
                occ[r].append((k, t, f, t, -1, end, place[r]))
                place[r] = k
    finish = [now] * state.m
    total = 0.0
    for r, mine in occ.items():
        units += len(mine)
        if mine:
            finish[r] = mine[-1][5]
        acc = 0.0
        for o in mine:
            acc += o[5]
        total += acc
    makespan = max(finish, default=now)
    critical = finish.index(makespan) if makespan > now else -1
    return Delta(max(makespan, now), total, critical, occ, units)


def nearest_robots(state: PlanState, lists: list[list[int]], robots: list[int], seed: int,
                   size: int) -> list[int]:
    """The ``size`` robots of ``robots`` whose current place or planned tasks lie nearest
    the seed robot's place and planned tasks (the seed first, then by distance m, ties: the
    lower index), in index order."""
    assert state.task_xy is not None and state.robot_xy is not None
    places = np.concatenate([state.task_xy, state.robot_xy])
    idx, owner = [], []
    for r in robots:
        idx.append(state.place[r])
        idx.extend(lists[r])
        owner.extend([r] * (len(lists[r]) + 1))
    xy = places[np.array(idx, dtype=np.int64)]
    own = np.array(owner, dtype=np.int64)
    anchors = xy[own == seed]
    d = np.full(len(xy), np.inf)
    for a in anchors:
        d = np.minimum(d, np.hypot(xy[:, 0] - a[0], xy[:, 1] - a[1]))
    score = np.full(state.m, np.inf)
    np.minimum.at(score, own, d)
    score[seed] = -1.0
    order = np.lexsort((np.arange(state.m), score))
    return sorted(int(r) for r in order[:size] if np.isfinite(score[r]) or r == seed)
