"""What each robot believes in ``coordination="distributed"``: the task list and its
teammates, built only from what the robot sensed itself and the messages it received.

A robot's belief changes only through (see :meth:`Beliefs.receive` and the ``learn_*``
methods):

- ``TASK`` (task, x, y, inspections): the task exists, where, how many inspections;
- ``ACCEPT`` (task) from s: s holds the task (and is busy), and no other;
- a message of a kind that frees its sender (an allocator's bid, say: the kind declares it,
  :attr:`~mrta_env.sim.messages.MessageKind.frees_sender`) from s: s holds no task;
- ``PERFORMED`` (task, left) from s: s inspected it (and is free); ``left`` inspections
  remain (0: complete);
- any message from s (``POSE`` included: the heartbeat): s was alive when it sent it;
- ``POSE`` from s (it carries the task s holds, -1 none): s holds that task and no other;
- its own inspection: it inspected the task; how many inspections are left (the task tells
  it);
- arriving at a complete task: the task is complete (the task refuses it);
- arriving where a teammate is inspecting: that teammate holds the task, and is alive (seen
  now: as good as a heartbeat, so that a teammate whose broadcasts it missed is not believed
  lost, and its task released, the instant after it was seen at work);
- silence: a teammate not heard for ``distributed.heartbeat_timeout`` s is believed failed:
  the task it held is free again in this robot's belief.

A task is open (claimable) in a robot's belief when it knows the task, believes it
incomplete, and believes nobody holds it: neither the task's holder entry (the last claim
or sighting) nor any teammate it believes in play and holding that task (``mate_task``:
another robot's claim overwriting the entry, then its bid clearing it, does not make a
teammate seen at work on the task forget it).

The positions of the tasks a robot knows are exact (they come in the TASK message), and
each robot knows its own state exactly. Teammates' positions are their last pose broadcast
(``Radio.known_pose``). Whether more tasks will arrive later is known to all (the task
source's schedule is public; its tasks are not).
"""

from __future__ import annotations

import numpy as np

from .messages import ACCEPT, PERFORMED, TASK, Message
from .records import ASSIGNED, FREE, RETIRED

__all__ = ["Beliefs"]


class Beliefs:
    """The beliefs of ``m`` robots about ``n`` task slots (arrays indexed by believer first).

    ``known`` (m, n) bool: the believer knows the task; ``required`` (n,) inspections of each
    task (the same wherever known); ``left`` (m, n) inspections the believer thinks remain;
    ``done_by`` (m, n, m) bool: the believer thinks robot s inspected task j;
    ``holder`` (m, n) robot the believer thinks holds the task (-1: none); ``heard`` (m, m)
    s: when the believer last heard from each teammate (-inf: never; its own entry is the
    clock); ``mate_task`` (m, m) task the believer thinks each teammate holds (-1 none).
    """

    def __init__(self, m: int, n: int, heartbeat_timeout: float) -> None:
        self.m, self.n = m, n
        self.timeout = float(heartbeat_timeout)
        self.known = np.zeros((m, n), dtype=bool)
        self.required = np.zeros(n, dtype=np.int64)
        self.left = np.zeros((m, n), dtype=np.int64)
        self.done_by = np.zeros((m, n, m), dtype=bool)
        self.holder = np.full((m, n), -1, dtype=np.int64)
        self.heard = np.full((m, m), -np.inf)
        self.mate_task = np.full((m, m), -1, dtype=np.int64)
        self.released: list[tuple[float, int, int, int]] = []  # (time, believer, task, holder)

    # ----------------------------------------------------------------- updates
    def learn_task(self, robot: int, task: int, inspections: int) -> None:
        """``robot`` learns that ``task`` exists and needs ``inspections`` inspections."""
        if not self.known[robot, task]:
            self.known[robot, task] = True
            self.required[task] = inspections
            self.left[robot, task] = inspections - int(self.done_by[robot, task].sum())

    def receive(self, robot: int, message: Message) -> None:
        """Update ``robot``'s belief with one received message."""
        s = message.sender
        self.heard[robot, s] = max(self.heard[robot, s], message.sent)
        kind = message.kind
        frees = message.schema is not None and message.schema.frees_sender
        if frees or kind == ACCEPT.name:
            # a robot holds one task at a time: a message that frees its sender (a bid, a
            # task performed) or its claim of another task means it holds no other (a
            # PERFORMED or ACCEPT it sent may be lost)
            keep = int(message.payload[0]) if kind == ACCEPT.name else -1
            stale = (self.holder[robot] == s)
            if keep >= 0:
                stale[keep] = False
            self.holder[robot, stale] = -1
            if self.mate_task[robot, s] != keep:
                self.mate_task[robot, s] = -1
        if kind == TASK.name:
            task, _, _, inspections = message.payload
            self.learn_task(robot, int(task), int(inspections))
        elif kind == ACCEPT.name:
            task = int(message.payload[0])
            self.holder[robot, task] = s
            self.mate_task[robot, s] = task
        elif kind == PERFORMED.name:
            task, left = int(message.payload[0]), int(message.payload[1])
            self._performed(robot, s, task, left)

    def _performed(self, robot: int, by: int, task: int, left: int) -> None:
        self.done_by[robot, task, by] = True
        if self.holder[robot, task] == by:
            self.holder[robot, task] = -1
        if self.mate_task[robot, by] == task:
            self.mate_task[robot, by] = -1
        if self.known[robot, task]:
            self.left[robot, task] = min(self.left[robot, task], max(left, 0))
        else:
            self.left[robot, task] = max(left, 0)

    def learn_own_inspection(self, robot: int, task: int, left: int) -> None:
        """``robot`` inspected ``task``; ``left`` inspections remain (the task tells it)."""
        self._performed(robot, robot, task, left)

    def learn_complete(self, robot: int, task: int) -> None:
        """``robot`` found ``task`` complete (it arrived and the task refused it)."""
        self.left[robot, task] = 0
        if self.holder[robot, task] >= 0:
            self.mate_task[robot, self.holder[robot, task]] = -1
        self.holder[robot, task] = -1

    def learn_holder(self, robot: int, task: int, holder: int, time: float) -> None:
        """``robot`` found ``holder`` inspecting ``task`` when it got there, at ``time`` (s):
        it holds the task, and it was alive then."""
        self.holder[robot, task] = holder
        self.mate_task[robot, holder] = task
        self.heard[robot, holder] = max(self.heard[robot, holder], time)

    def hear_beacons(self, fresh: np.ndarray, held: np.ndarray) -> None:
        """Pose broadcasts newer than anything heard before (``fresh`` (m, m) bool, believer
        x sender) said which task each sender holds (``held`` (m, m), -1: none): the believer
        drops the sender as holder of any other task (a PERFORMED it missed) and takes it as
        the holder of that one (an ACCEPT it missed). Call before the messages of the same
        instant, which are newer."""
        np.fill_diagonal(fresh, False)
        if not fresh.any():
            return
        rows, senders = np.nonzero(fresh)
        tasks = held[rows, senders].astype(np.int64)
        holds = tasks >= 0
        # each pair clears the believer's entries naming the sender (other senders' entries
        # are untouched, so the pairs of one believer do not interfere), then sets its task
        stale = self.holder[rows] == senders[:, None]
        stale[np.flatnonzero(holds), tasks[holds]] = False
        pair, task = np.nonzero(stale)
        self.holder[rows[pair], task] = -1
        r, s, j = rows[holds], senders[holds], tasks[holds]
        open_ = self.known[r, j] & (self.left[r, j] > 0)
        self.holder[r[open_], j[open_]] = s[open_]
        self.mate_task[rows, senders] = tasks

    def expire(self, time: float, alive: np.ndarray) -> None:
        """Release, in every believer's view, the tasks held by teammates silent for longer
        than the heartbeat timeout at ``time`` (s); ``alive`` (m,) are the believers still in
        play. Each release is logged in :attr:`released`."""
        lost = self.believed_lost(time)
        held = (self.holder >= 0) & alive[:, None]
        if not held.any():
            return
        rows, tasks = np.nonzero(held)
        holders = self.holder[rows, tasks]
        gone = lost[rows, holders]
        for r, j, h in zip(rows[gone].tolist(), tasks[gone].tolist(), holders[gone].tolist()):
            self.holder[r, j] = -1
            self.mate_task[r, h] = -1
            self.released.append((time, r, j, h))

    # ----------------------------------------------------------------- queries
    def believed_lost(self, time: float) -> np.ndarray:
        """(m, m) bool: the believer has not heard from the teammate for longer than the
        heartbeat timeout (never itself)."""
        lost = time - self.heard > self.timeout
        np.fill_diagonal(lost, False)
        return lost

    def complete(self) -> np.ndarray:
        """(m, n) bool: believed complete (known and no inspection left)."""
        return self.known & (self.left <= 0)

    def mates_holding(self, time: float) -> np.ndarray:
        """(m, n) the lowest-index teammate each believer believes in play at ``time`` (s)
        and holding each task (``mate_task``), -1 for none."""
        m = self.m
        out = np.full((m, self.n), m, dtype=np.int64)
        live = (self.mate_task >= 0) & ~self.believed_lost(time)
        np.fill_diagonal(live, False)
        rows, mates = np.nonzero(live)
        if len(rows):
            np.minimum.at(out, (rows, self.mate_task[rows, mates]), mates)
        out[out == m] = -1
        return out

    def claimable(self, free: np.ndarray, inspected: np.ndarray, time: float) -> np.ndarray:
        """(m, n) bool: what each free robot may claim by its belief at ``time`` (s): a known
        task, believed incomplete and held by nobody (see the module docstring), that it has
        not inspected (``inspected`` (m, n), the truth about itself)."""
        open_tasks = self.known & (self.left > 0) & (self.holder < 0)
        if np.count_nonzero(self.mate_task >= 0):
            open_tasks &= self.mates_holding(time) < 0
        return free[:, None] & open_tasks & ~inspected

    def may_claim(self, robot: int, task: int, inspected: bool, time: float) -> bool:
        """The entry ``claimable(free, inspected, time)[robot, task]`` for a free ``robot``,
        alone (``inspected``: whether it inspected ``task``)."""
        if not (self.known[robot, task] and self.left[robot, task] > 0
                and self.holder[robot, task] < 0 and not inspected):
            return False
        mates = np.flatnonzero(self.mate_task[robot] == task)
        mates = mates[mates != robot]
        return not np.count_nonzero(time - self.heard[robot, mates] <= self.timeout)

    def live_holders(self, time: float) -> np.ndarray:
        """(m, n) the holder each believer believes each task has at ``time`` (s), -1 for
        none: the task's holder entry unless it believes that holder lost, else a teammate
        it believes in play and holding the task (:meth:`mates_holding`)."""
        lost = self.believed_lost(time)
        rows = np.arange(self.m)[:, None]
        out = np.where((self.holder >= 0) & lost[rows, np.maximum(self.holder, 0)], -1,
                       self.holder)
        if np.count_nonzero(self.mate_task >= 0):
            out = np.where(out >= 0, out, self.mates_holding(time))
        return out

    def mate_statuses(self, time: float, status: np.ndarray) -> np.ndarray:
        """(m, m) the status codes each believer believes its teammates have at ``time``
        (s): its own truly (``status``), RETIRED for teammates it believes lost, ASSIGNED for
        those it believes hold a task, else FREE."""
        out = np.where(self.mate_task >= 0, ASSIGNED, FREE).astype(np.int64)
        out[self.believed_lost(time)] = RETIRED
        np.fill_diagonal(out, status)
        return out
