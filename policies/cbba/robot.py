"""CBBA over the radio: one robot's protocol (:class:`CBBARobot`).

Each robot keeps its own CBBA state, built only from its belief and the CBBA messages it
received: winning bids ``y`` and winners ``z`` over every item (inspection slot: ``task *
m + slot``, m the team size), timestamps ``s`` (when it last had news from each teammate,
directly or relayed), its bundle and path. At every step it is woken for:

1. **The board** (its belief): a slot that someone inspected is consumed (the item that
   inspector held, by this robot's belief; else, or when the belief's count of inspections
   left says more are done, open slots with no winner first, then the lowest bids, ties to
   the highest slot); a complete task consumes all its slots. A consumed item of its
   bundle is released with the items after it (unless it is the task it held and
   inspected: executed). A teammate
   believed lost (its status RETIRED in the belief: the heartbeat timeout) has its bids
   reset and is ignored as a winner in what others send. A task a teammate holds is not bid
   for (as in the ideal mode): an item of it in the bundle is released.
2. **Consensus**: each received ``CBBA`` part (:mod:`policies.cbba.messages`) goes through
   Table 1 (:func:`policies.cbba.consensus.apply`) item by item, the timestamps merge, and
   the bundle is released from the first item it was outbid on. It keeps (and relays) what
   it hears of every item not consumed, tasks it does not know yet included: else its
   "nobody wins it" would undo a teammate's news by the timestamp rows.
3. **Phase 1**: the bundle is extended (:func:`policies.cbba.bundle.build`) when anything
   above changed, the path planned from where the robot is (a robot holding a task: from
   that task, when it will be done there).
4. **Execution**: a free robot claims the first task of its path once its bid for that
   item has been on the air for ``settle`` bid windows (the teammates' answers to it have
   had time to come), if its belief lets it claim it. The item it holds is then
   *committed*: its bid becomes
   :data:`~policies.cbba.bundle.COMMITTED` (nobody outbids it) and it leaves the bundle (the
   path now starts where it ends). A claim that ends without an inspection (the task was
   complete or taken) frees the item again.
5. **Messages**: when its ``y``/``z`` changed, it broadcasts its whole belief (in parts), at
   most once per bid window (a message rate bounded whatever it hears: no livelock); and
   again every ``refresh`` windows while work is left, so that what the radio lost is said
   again.

Everything it decides on comes from its own view: its belief of the board (tasks,
inspections, holders, teammates' last broadcast poses) and its inbox.
"""

from __future__ import annotations

import math

import numpy as np

from mrta_env import Status

from ..common.protocol import RobotAct, RobotProtocol, RobotView
from ..interface import TeamSpec
from .allocator import CBBAAllocator, release_times
from .bundle import COMMITTED, NOBODY, Bundle, build, first_outbid, float32, release_from
from .consensus import apply
from .messages import CBBA, MAX_TEAM, decode, encode
from .path import HORIZON, PathModel

__all__ = ["REFRESH", "SETTLE", "CBBARobot", "cbba_robot"]

SETTLE = 1.0  # bid windows a robot's bid for its first item is on the air before it claims
REFRESH = 4.0  # bid windows between broadcasts of an unchanged belief


class CBBARobot(RobotProtocol):
    """One robot's CBBA (see the module docstring): ``tasks`` the task capacity (n),
    ``speed`` m/s and ``dwell`` s of its planning model, ``max_bundle`` items,
    ``horizon`` s, ``plan_held`` as in :class:`~policies.cbba.allocator.CBBAAllocator`,
    ``settle`` and ``refresh`` in bid windows."""

    def __init__(self, index: int, m: int, rng: np.random.Generator, tasks: int,
                 speed: float, dwell: float = 0.0, max_bundle: int = 6,
                 horizon: float = HORIZON, plan_held: bool = False,
                 settle: float = SETTLE, refresh: float = REFRESH) -> None:
        super().__init__(index, m, rng)
        if m > MAX_TEAM:
            raise ValueError(f"distributed CBBA runs teams of up to {MAX_TEAM} robots (a "
                             f"message part must hold every slot of a task); got {m}")
        self.n, self.speed, self.dwell = tasks, float(speed), float(dwell)
        self.max_bundle, self.horizon, self.plan_held = max_bundle, float(horizon), plan_held
        self.settle, self.refresh = float(settle), float(refresh)
        size = tasks * m
        self.y = np.zeros(size)
        self.z = np.full(size, NOBODY, dtype=np.int64)
        self.s = np.full(m, -np.inf)
        self.done = np.zeros(size, dtype=bool)  # slots consumed (inspected), by my belief
        self.seen = np.zeros((m, tasks), dtype=bool)  # inspections taken in
        self.lost = np.zeros(m, dtype=bool)
        self.bundle = Bundle(index, m)
        self.holding = -1  # the committed item of the task I hold (-1: none)
        self.sent = (self.y.copy(), self.z.copy())
        self.last_sent = -math.inf
        self.said: dict[int, tuple[float, float]] = {}  # item -> (my bid, first on the air)
        self.stale = True  # something changed since the last phase 1

    # ----------------------------------------------------------------- the step
    def act(self, view: RobotView) -> RobotAct:
        if int(view.board.status[self.index]) > Status.INSPECTING:
            return RobotAct(wake=math.inf)  # out of play (failed or retired): silent
        now = float(view.time)
        self.s[self.index] = float32(now)
        self._sync_board(view)
        for msg in view.inbox:
            if msg.kind == CBBA.name:
                self._receive(msg.sender, msg.payload, now)
        item = first_outbid(self.bundle, self.z)
        if item >= 0:
            release_from(self.bundle, item, self.y, self.z)
            self.stale = True
        self._holding(view)
        if self.stale:
            for it, bid in build(self.bundle, self._model(view), self.y, self.z,
                                 self._open_items(view), self._allowed(view), self.max_bundle,
                                 prefer=self.index):
                self.y[it], self.z[it] = bid, self.index
            self.stale = False
        act = RobotAct()
        self._claim(view, act)
        self._broadcast(view, act)
        return act

    # ----------------------------------------------------------------- the board
    def _sync_board(self, view: RobotView) -> None:
        """Consume inspected slots, reset the bids of teammates believed lost, release the
        items of tasks held by teammates (see the module docstring, 1)."""
        b = view.board
        new = np.argwhere(np.asarray(b.inspected, dtype=bool) & ~self.seen)
        for robot, task in new.tolist():
            self.seen[robot, task] = True
            mine = [it for it in self._slots(task) if self.z[it] == robot and not self.done[it]]
            if mine:
                self._consume(mine[0], executed=robot == self.index)
        left = np.where(b.on_board, b.remaining, 0)
        open_count = self._open_items(view).reshape(self.n, self.m).sum(axis=1)
        for task in np.flatnonzero(open_count > left).tolist():
            # more inspections done than I saw: no-winner slots first, from the top down
            open_ = [it for it in self._slots(task, int(b.required[task])) if not self.done[it]]
            order = sorted(open_, key=lambda it: (self.z[it] != NOBODY, self.y[it], -it))
            for it in order[:len(open_) - int(left[task])]:
                self._consume(it, executed=False)
        lost = np.asarray(b.status) == Status.RETIRED
        lost[self.index] = False
        self.lost = lost
        gone = (self.z != NOBODY) & lost[np.maximum(self.z, 0)]
        if gone.any():
            self.y[gone], self.z[gone] = 0.0, NOBODY
            self.stale = True
        if not self.plan_held:
            held = (b.assigned >= 0) & (b.assigned != self.index)
            for it in list(self.bundle.items):
                if it in self.bundle.items and held[it // self.m]:
                    release_from(self.bundle, it, self.y, self.z)
                    self.y[it], self.z[it] = 0.0, NOBODY
                    self.stale = True

    def _slots(self, task: int, count: int | None = None) -> list[int]:
        """The items of ``task`` (its first ``count`` slots; None: all m)."""
        return [task * self.m + q for q in range(self.m if count is None else count)]

    def _consume(self, item: int, executed: bool) -> None:
        """Slot ``item`` is inspected: no winner any more; out of the bundle (releasing the
        items after it, unless it is the task this robot held and inspected)."""
        self.done[item] = True
        if item == self.holding:
            self.holding = -1
        elif item in self.bundle.items:
            if executed:
                self.bundle.drop(item)
            else:
                release_from(self.bundle, item, self.y, self.z)
        self.y[item], self.z[item] = 0.0, NOBODY
        self.stale = True

    def _holding(self, view: RobotView) -> None:
        """Keep the committed item in step with the task held (see the module docstring, 4)."""
        held = -1 if view.free else int(view.board.task[self.index])
        it = self.holding
        if it >= 0 and (held != it // self.m or self.z[it] != self.index):
            # the claim ended without an inspection, or a teammate committed the same slot
            if self.z[it] == self.index:
                self.y[it], self.z[it] = 0.0, NOBODY
            self.holding, self.stale = -1, True
        if held >= 0 and self.holding < 0:
            free = [q for q in self._slots(held, int(view.board.required[held]))
                    if not self.done[q] and self.y[q] < COMMITTED]
            if free:
                self.holding = min(free, key=lambda q: (self.z[q] != NOBODY, self.y[q], q))
                if self.holding in self.bundle.items:
                    self.bundle.drop(self.holding)
                self.y[self.holding], self.z[self.holding] = COMMITTED, self.index
                self.stale = True

    def _open_items(self, view: RobotView) -> np.ndarray:
        """(n * m,) bool: the slots to win, by my belief (known, not consumed)."""
        required = np.asarray(view.board.required)
        exists = np.arange(self.m)[None, :] < required[:, None]
        return exists.reshape(-1) & ~self.done

    def _allowed(self, view: RobotView) -> np.ndarray:
        """(n,) bool: the tasks I may bid for (known, open, not inspected by me, not the one I
        hold, and unless ``plan_held``, not held by a teammate)."""
        b = view.board
        ok = b.on_board & (b.remaining > 0) & ~b.inspected[self.index]
        if not view.free:
            ok[int(b.task[self.index])] = False
        if not self.plan_held:
            ok &= (b.assigned < 0) | (b.assigned == self.index)
        return ok

    def _model(self, view: RobotView) -> PathModel:
        """My planning model now: from where I am, or from the task I hold when I will be
        done there (its distance from my GPS position at my speed, plus the dwell)."""
        b = view.board
        release = release_times(b, self.speed, self.dwell) if self.plan_held \
            else np.full(self.n, -np.inf)
        start_xy, start = np.asarray(view.xy, float), float(view.time)
        if not view.free:
            task = int(b.task[self.index])
            d = 0.0 if int(b.status[self.index]) == Status.INSPECTING \
                else math.hypot(*(view.xy - b.task_xy[task]))
            start_xy = np.asarray(b.task_xy[task], float)
            start += d / self.speed + self.dwell
        return PathModel(start_xy=start_xy, start_time=start, task_xy=b.task_xy,
                         release=release, speed=self.speed, dwell=self.dwell,
                         horizon=self.horizon)

    # ----------------------------------------------------------------- consensus
    def _receive(self, sender: int, payload: tuple, now: float) -> None:
        """Table 1 over the items of the tasks a received part covers (not consumed here);
        an item it does not list is one the sender believes nobody wins. Only the items it
        lists and those this robot believes won can disagree (the rest are none and none)."""
        part = decode(payload, self.m)
        first, last = part.first, min(part.last, self.n - 1)
        if last < first:
            return
        lo, hi = first * self.m, (last + 1) * self.m
        listed = (part.items >= lo) & (part.items < hi)
        items, zk, yk = part.items[listed], part.winners[listed], part.bids[listed]
        gone = (zk != NOBODY) & self.lost[np.maximum(zk, 0)]
        zk, yk = np.where(gone, NOBODY, zk), np.where(gone, 0.0, yk)
        said = np.zeros(hi - lo, dtype=bool)
        said[items - lo] = True
        unsaid = lo + np.flatnonzero((self.z[lo:hi] != NOBODY) & ~said)
        items = np.concatenate([items, unsaid])
        zk = np.concatenate([zk, np.full(len(unsaid), NOBODY, dtype=np.int64)])
        yk = np.concatenate([yk, np.zeros(len(unsaid))])
        keep = ~self.done[items]
        out = apply(self.index, sender, items[keep], yk[keep], zk[keep],
                    part.s.astype(np.float32).astype(float), self.y, self.z, self.s,
                    float32(now))
        if out.changed:
            self.stale = True

    # ----------------------------------------------------------------- acting
    def _claim(self, view: RobotView, act: RobotAct) -> None:
        """Claim the first task of my path once my bid for it has been on the air for
        ``settle`` windows (the answers to it have had time to come)."""
        head = self.bundle.path[0] if self.bundle.path else -1
        if head < 0 or not view.free:
            return
        bid, said = self.said.get(head, (None, math.inf))
        if bid != self.bundle.bids[head]:
            said = math.inf
        task = head // self.m
        due = said + self.settle * view.bid_window
        if view.time + 1e-9 >= due and view.mask[task]:
            act.claim = task
            self.bundle.drop(head)
            self.holding = head
            self.y[head], self.z[head] = COMMITTED, self.index
            self.stale = True
        elif view.mask[task] and math.isfinite(due):
            act.wake = due

    def _broadcast(self, view: RobotView, act: RobotAct) -> None:
        """Send my belief when it changed (at most once per window) or every ``refresh``
        windows while work is left; set the timer for what is due next."""
        now, window = float(view.time), view.bid_window
        changed = not (np.array_equal(self.y, self.sent[0])
                       and np.array_equal(self.z, self.sent[1]))
        work = bool((view.board.on_board & (view.board.remaining > 0)).any())
        next_ok = self.last_sent + window
        due = next_ok if changed else self.last_sent + self.refresh * window
        if (changed or work) and now + 1e-9 >= due:
            for payload in encode(self.s, self.y, self.z, self.m, self.n):
                act.messages.append((CBBA, payload, None))
            self.sent = (self.y.copy(), self.z.copy())
            self.last_sent = now
            due = now + self.refresh * window
            bids = self.bundle.bids
            self.said = {it: (b, self.said[it][1] if it in self.said and self.said[it][0] == b
                              else now) for it, b in bids.items()}
            if self.bundle.path and view.free:  # when my first item's bid will have settled
                due = min(due, self.said[self.bundle.path[0]][1] + self.settle * window)
        if changed or work:
            wake = due if act.wake is None else min(act.wake, due)
            act.wake = wake


def cbba_robot(allocator: CBBAAllocator, index: int, team: TeamSpec,
               rng: np.random.Generator) -> CBBARobot:
    """Robot ``index``'s protocol, with the allocator's options (the spec's robot factory)."""
    return CBBARobot(index, len(team.agents), rng, tasks=team.max_tasks, speed=team.speed,
                     dwell=team.dwell_time, max_bundle=allocator.max_bundle,
                     horizon=allocator.horizon, plan_held=allocator.plan_held)
