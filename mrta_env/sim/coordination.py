"""The world's side of coordination: the robots' pose broadcasts over the radio and, in the
distributed mode, claims by belief, protocol messages, deliveries into the beliefs and the
refusals a robot meets at a task its belief got wrong.

In ``coordination="distributed"`` a robot claims by its own belief (see
:mod:`mrta_env.sim.distributed`); when its belief was wrong, it finds out at the task: a
complete task refuses it, and a teammate inspecting there is seen (``refused`` events: it
learns the fact and is free to re-decide); a robot that learns by radio that the task it is
driving to is complete gives it up (``abandon``). The distance it drove toward such a task is
its wasted travel. The physical rules stay in :class:`~mrta_env.sim.core.WorldCore`.

:class:`CoordinationMixin` is a base of :class:`~mrta_env.sim.core.WorldCore` and works on
its state (``status``, ``task``, ``board``, ``radio``, ``accounts``, the distributed layer
``net``, the logs); it is not used on its own. Times in s, distances in m, angles in rad.
"""

from __future__ import annotations

import numpy as np

from .radio import POSE_FIELDS
from .records import ASSIGNED, FREE, INSPECTING
from .tasks import UNASSIGNED, AllocationRuleError

__all__ = ["CoordinationMixin"]


class CoordinationMixin:
    """Radio traffic and the distributed mode's rules of a :class:`WorldCore`."""

    def _claim_by_belief(self, robot: int, task: int) -> None:
        if not (0 <= task < self.capacity and self.net.beliefs.known[robot, task]):
            raise AllocationRuleError(f"robot {robot} cannot claim task {task}: it does not "
                                      "know that task")
        if self.board.inspected[robot, task]:
            raise AllocationRuleError(f"robot {robot} already inspected task {task}")
        others = (self.task == task) & ((self.status == ASSIGNED) | (self.status == INSPECTING))
        if others.any():
            self.conflicts[robot] += 1

    def _broadcast_poses(self, time: float, repeats: int = 1, xy: np.ndarray | None = None,
                         heading: np.ndarray | None = None,
                         speed: np.ndarray | None = None) -> None:
        """Every robot in play broadcasts its GPS pose, speed and yaw rate (and, in the
        distributed mode, the task it holds; sent at ``time``, s; ``repeats``: see
        :meth:`Radio.broadcast_poses`). ``xy`` (m, 2) m, ``heading`` (m,) rad and ``speed``
        (m,) m/s stand for the current GPS readings and speeds when given (a motion model that
        knows the poses at ``time``)."""
        alive = self.alive
        poses = np.empty((self.m, POSE_FIELDS))
        if xy is None:
            poses[:, :3] = self.gps
        else:
            poses[:, :2] = xy
            poses[:, 2] = heading
        poses[:, 3] = self.speed if speed is None else speed
        poses[:, 4] = self.omega
        poses[:, 5] = self.task
        self.radio.broadcast_poses(time, alive.nonzero()[0], poses, alive, repeats)

    def send_protocol(self, kind: str, robot: int, payload: tuple, seq: int | None) -> None:
        """An allocator's message from ``robot`` (distributed mode; checked by the caller). A
        BID in the same bidding round (``seq``) as the robot's previous BID is a re-bid."""
        if kind == "BID" and seq is not None:
            if seq == self._last_bid_seq[robot]:
                self.rebids[robot] += 1
            self._last_bid_seq[robot] = seq
        self.net.send(kind, robot, payload, self.time, self.alive, self._positions(), seq)

    def coordination_due(self) -> bool:
        """Distributed mode: some robot in play has unread messages or a timer that came due
        (the env then returns from its step, even before the clock moves)."""
        net = self.net
        if net is None:
            return False
        alive = self.alive
        self.timer_fired |= net.due_timers(self.time) & alive
        return bool((net.has_mail() & alive).any() or self.timer_fired.any())

    def _send(self, kind: str, robot: int, payload: tuple) -> None:
        """``robot``'s software broadcasts a real message (distributed mode)."""
        self.net.send(kind, robot, payload, self.time, self.alive, self._positions())

    def _coordinate(self) -> None:
        """Distributed mode, after the radio delivered: start-up, beliefs, re-announcements,
        tasks given up because the robot learned they are complete."""
        net = self.net
        if net is None:
            return
        alive, b = self.alive, net.beliefs
        known_time = self.radio.known_time
        b.hear_beacons(known_time > b.heard, self.radio.known_pose[:, :, 5])
        b.heard = np.maximum(b.heard, known_time)
        before = len(b.released)
        net.deliver(self.time, alive)
        self._log_releases(b.released[before:])
        net.reannounce_due(self.time, alive, self._positions(), self.board.xy,
                           self.board.required)
        going = np.flatnonzero(self.status == ASSIGNED)
        for robot in going.tolist():
            task = int(self.task[robot])
            if b.left[robot, task] <= 0:
                self._refuse(robot, task, "complete", kind="abandon")

    def _begin_coordination(self) -> None:
        """At t = 0, after the first tasks arrived: the distributed mode's start-up."""
        if self.net is not None:
            self.net.start(self.time, self.alive, self._positions(), self.board.xy,
                           self.board.required, self.board.arrived)

    def _log_releases(self, released: list[tuple[float, int, int, int]]) -> None:
        """Count the first release, by any believer, of a task whose holder really failed."""
        failed = {r for _, r, _ in self.failures}
        done = {(task, holder) for _, task, holder in self.releases}
        for time, _, task, holder in released:
            if holder in failed and (task, holder) not in done:
                self.releases.append((time, task, holder))
                done.add((task, holder))
                self._log("release", holder, task)

    def _refusal(self, robot: int, task: int) -> str:
        """Why ``robot`` may not inspect ``task`` on arriving there ('' when it may): only in
        the distributed mode, where claims are not exclusive."""
        if self.net is None:
            return ""
        if self.board.complete[task]:
            return "complete"
        if task in self._tick_inspected:  # one inspection per task per instant
            return f"occupied:{self._tick_inspected[task]}"
        inspecting = np.flatnonzero((self.task == task) & (self.status == INSPECTING))
        inspecting = inspecting[inspecting != robot]
        return f"occupied:{int(inspecting[0])}" if len(inspecting) else ""

    def _refuse(self, robot: int, task: int, why: str, kind: str = "refused") -> None:
        """``robot`` gives up ``task`` (it learned ``why``): free again, its travel wasted."""
        self.status[robot] = FREE
        self.task[robot] = UNASSIGNED
        self.refusals[robot] += kind == "refused"
        self.wasted[robot] += self.accounts.distance[robot] - self._claimed_at[robot]
        beliefs = self.net.beliefs
        if why == "complete":
            beliefs.learn_complete(robot, task)
        elif why.startswith("occupied:"):
            beliefs.learn_holder(robot, task, int(why.split(":")[1]))
        self._after_refusal(robot, task)
        self._log(kind, robot, task)

    def _after_refusal(self, robot: int, task: int) -> None:
        """``robot`` stopped going to ``task`` (distributed mode)."""
