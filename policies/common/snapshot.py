"""The arrays a scripted decision works on, extracted from one step's observations and infos,
and the template every scripted allocator follows (:class:`SnapshotAllocator`): its retire
rule (when robots stop), the env options the rule needs, and its decision statistics.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from mrta_env import BoardView, Status
from mrta_env.sim.messages import ACCEPT, PERFORMED

from ..interface import Broadcast, Claims, Decision, TeamSpec
from .matching import RoundResult, distances, greedy_matching
from .messages import BID
from .stats import DecisionStats, assignment_of

# an array-level decision core: (robot_xy, task_xy, eligible) -> RoundResult-like or assignment
Core = Callable[[np.ndarray, np.ndarray, np.ndarray], "RoundResult | np.ndarray"]

__all__ = ["RETIRE_RULES", "SnapshotAllocator", "Snapshot", "round_messages", "snapshot"]

# when a robot's controller terminates: as soon as it can inspect nothing more (no task on the
# board it has not inspected, and no more arrivals), or only when the whole episode ends
RETIRE_RULES = ("when_useless", "at_end")

# the objective's cost of a robot-task pair under a weighted objective: the distance divided
# by the task's priority to this power (see SnapshotAllocator._scenario). Measured (kinematic,
# 4 robots, 12 tasks of priority 1 or 4, 1-3 inspections, ten worlds): the sum of weighted
# completion times with powers 0 / 0.5 / 1 was 12,243 / 11,995 / 12,570 s for greedy and
# 12,054 / 11,918 / 12,596 s for the online Hungarian; with the full priority (Smith's rule)
# robots cross the arena for heavy tasks and leave light ones near them for later.
PRIORITY_EXPONENT = 0.5


@dataclass(frozen=True)
class Snapshot:
    """The arrays a decision works on (m robots, n task slots).

    ``robot_xy`` (m, 2) m, ``task_xy`` (n, 2) m, ``eligible`` (m, n) bool: the action masks of
    the free robots still in play (robot free; task on the board, unheld, not inspected by
    it). ``inspections``: ``(robot, task)`` of the inspections since the previous step.
    ``reported`` (m,) bool: the agents that have an observation this step (in play).
    ``weights`` (n,): the tasks' weights when the allocator plans for a weighted objective,
    ``priority ** PRIORITY_EXPONENT`` (None: priority-blind, every task weighs the same);
    ``speeds`` (m,): each robot's top speed (m/s) in a team of mixed speeds (None: one
    speed). :attr:`cost` divides the distances by both (:attr:`scale`).
    """

    board: BoardView
    agents: tuple[str, ...]
    robot_xy: np.ndarray
    task_xy: np.ndarray
    eligible: np.ndarray
    inspections: tuple[tuple[int, int], ...]
    reported: np.ndarray
    weights: np.ndarray | None = None
    speeds: np.ndarray | None = None

    @property
    def free(self) -> np.ndarray:
        """(m,) bool: robots free and in play."""
        return self.board.status == Status.FREE

    @functools.cached_property
    def dist(self) -> np.ndarray:
        """(m, n) robot-task distances (m), computed once per snapshot (read-only)."""
        out = distances(self.robot_xy, self.task_xy)
        out.flags.writeable = False
        return out

    @functools.cached_property
    def cost(self) -> np.ndarray:
        """(m, n) the objective's cost of each robot-task pair: the distance (m), divided by
        the task's weight under a weighted objective (:attr:`weights`: a damped form of
        Smith's weighted-shortest-first rule for the weighted completion time), read-only."""
        scale = self.scale
        if scale is None:
            return self.dist
        out = self.dist / scale
        out.flags.writeable = False
        return out

    @functools.cached_property
    def scale(self) -> np.ndarray | None:
        """(m, n) what the distances are divided by in :attr:`cost`: robot speed (m/s) times
        task weight (each 1 when not set); None when neither is set."""
        if self.weights is None and self.speeds is None:
            return None
        m, n = self.eligible.shape
        speeds = np.ones(m) if self.speeds is None else self.speeds
        weights = np.ones(n) if self.weights is None else self.weights
        return speeds[:, None] * weights[None, :]

    @functools.cached_property
    def greedy(self) -> RoundResult:
        """The greedy assignment of this snapshot (Algorithm 2's outcome: closest eligible
        pairs first, :func:`~policies.common.matching.greedy_matching` over :attr:`cost`,
        the distances unless the snapshot is weighted),
        computed once: the greedy allocator's decision and every allocator's yardstick in
        the decision statistics."""
        return greedy_matching(self.cost, self.eligible)

    def performed(self) -> tuple[Broadcast, ...]:
        """One task-performed broadcast per inspection since the previous step, from the
        robot that performed it."""
        return tuple(Broadcast(self.agents[r], PERFORMED) for r, _ in self.inspections)

    def accepts(self, assignment: np.ndarray) -> tuple[Broadcast, ...]:
        """One ACCEPT per robot with ``assignment >= 0`` ((m,) task or -1)."""
        return tuple(Broadcast(self.agents[r], ACCEPT) for r in np.flatnonzero(assignment >= 0))

    def actions(self, assignment: np.ndarray) -> Claims:
        """``{agent: task + 1}`` for every robot with ``assignment >= 0``, kept as the array
        until the env reads it (:class:`~policies.interface.Claims`)."""
        return Claims(self.agents, assignment)

    def solve(self, core: Core) -> tuple[np.ndarray, np.ndarray]:
        """Run an array-level decision core ``core(robot_xy, task_xy, eligible)`` on the
        robots and tasks that have an eligible pair; returns ``(assignment, bids)``, both
        (m,) over the snapshot's agents (task ids or -1; BID counts, zeros when the core
        returns a bare assignment). A weighted snapshot, or one of a team of mixed speeds
        (:attr:`scale` set), calls ``core(robot_xy, task_xy, eligible, scale)`` with the
        scale of those pairs (the core divides its distances by it)."""
        m = len(self.agents)
        assignment = np.full(m, -1, dtype=np.int64)
        bids = np.zeros(m, dtype=np.int64)
        robots = np.flatnonzero(self.eligible.any(axis=1))
        if len(robots):
            tasks = np.flatnonzero(self.eligible.any(axis=0))
            args = (self.robot_xy[robots], self.task_xy[tasks],
                    self.eligible[robots][:, tasks])
            scale = self.scale
            res = core(*args) if scale is None else core(*args, scale[robots][:, tasks])
            counted = hasattr(res, "bids")  # a RoundResult-like tuple, or a bare assignment
            sub = res.assignment if counted else np.asarray(res)
            assignment[robots] = np.where(sub >= 0, tasks[sub], -1)
            if counted:
                bids[robots] = res.bids
        return assignment, bids

    def decision(self, assignment: np.ndarray, bids: np.ndarray | None = None) -> Decision:
        """The claims of ``assignment`` with this round's messages: the task-performed
        broadcasts, ``bids`` BIDs per robot and one ACCEPT per claim."""
        bids = np.zeros(len(self.agents), dtype=np.int64) if bids is None else bids
        return Decision(actions=self.actions(assignment),
                        messages=self.performed() + round_messages(self.agents, bids,
                                                                   assignment))


def snapshot(agents: Sequence[str], observations: Mapping[str, Any],
             infos: Mapping[str, Any]) -> Snapshot | None:
    """Extract the decision arrays from one step's observations and infos; None when no agent
    reported (the episode is over)."""
    if not infos:
        return None
    first = next(iter(infos.values()))
    if "board" not in first:
        raise KeyError("infos carry no 'board' (the env runs with infos='numeric'): give each "
                       "agent's info env.board_view(agent), as policies.rollout does "
                       "(policies.rollout.with_boards)")
    board: BoardView = first["board"]
    n = len(board.required)
    rows = [observations.get(agent) for agent in agents]
    reported = np.array([obs is not None for obs in rows], dtype=bool)
    none = np.zeros(n + 1, dtype=np.int8)
    masks = np.array([none if obs is None else obs["action_mask"] for obs in rows])
    eligible = masks[:, 1:].astype(bool).reshape(len(rows), n)
    eligible &= ((board.status == Status.FREE) & reported)[:, None]
    inspections = tuple((e.robot, e.task) for e in board.events if e.kind == "inspection")
    return Snapshot(board=board, agents=tuple(agents), robot_xy=board.poses[:, :2],
                    task_xy=board.task_xy, eligible=eligible, inspections=inspections,
                    reported=reported)


class SnapshotAllocator(ABC):
    """Base class of the allocators that decide from a :class:`Snapshot` (every scripted one
    and the learned one): :meth:`decide` extracts the snapshot
    (no decision when no agent reported: the episode is over) and hands it to
    :meth:`_decide`, which subclasses implement. :meth:`reset` stores the team and seeds
    ``self.rng`` (call ``super().reset`` when overriding).

    **When robots stop**, ``retire`` (default: the class's ``default_retire``, what the
    thesis's text says for that allocator): ``"when_useless"``, a robot's controller
    terminates as soon as it can inspect nothing more (every task on the board inspected by
    it, and no more arrivals); ``"at_end"``, every robot keeps its controller (and its clock)
    running until all work is done, idle. The env carries the rule out
    (:meth:`reset_options`: ``auto_retire`` retires useless robots at the control tick their
    last task-performed signal arrives); if the env does not retire them itself, a
    ``"when_useless"`` allocator retires them at its next decision point.

    **Statistics**: every decision is logged (:class:`policies.common.stats.DecisionStats`:
    claims with the claimer's distances to the claimed, nearest eligible and nearest free
    task; agreement with the greedy assignment on the same snapshot); :meth:`stats`
    summarises the episode so far.

    **Distributed mode**: the plug-in's spec says how each robot runs it
    (:attr:`policies.spec.AllocatorSpec.robot`, built from this allocator and its options).
    """

    name: ClassVar[str] = "allocator"
    default_retire: ClassVar[str] = "when_useless"

    def __init__(self, retire: str | None = None, priority_aware: bool = True) -> None:
        retire = self.default_retire if retire is None else retire
        if retire not in RETIRE_RULES:
            raise ValueError(f"unknown retire {retire!r} for {self.name}; expected one of "
                             f"{', '.join(RETIRE_RULES)}")
        self.retire = retire
        if not isinstance(priority_aware, bool):
            raise ValueError(f"priority_aware must be True or False, got {priority_aware!r}")
        self.priority_aware = priority_aware
        self.team: TeamSpec | None = None
        self.rng = np.random.default_rng()
        self.decision_stats = DecisionStats()

    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        """Start an episode with ``team``; the same seed gives the same decisions."""
        self.team = team
        self.rng = np.random.default_rng(seed)
        self.decision_stats = DecisionStats()

    def reset_options(self) -> dict[str, Any]:
        """How the env must run for this allocator's rules, as ``env.reset(options=...)``:
        ``auto_retire`` (the env retires useless robots itself, at the control tick their
        last task-performed signal arrives) for ``retire="when_useless"`` only.
        :func:`policies.rollout` resets the env with them, so that however the env was
        built one allocator gives one episode."""
        return {"auto_retire": self.retire == "when_useless"}

    def stats(self) -> dict[str, float | int]:
        """The decisions since :meth:`reset` in plain numbers
        (:data:`policies.stats.STAT_COLUMNS`): claims, the share that skip the claimer's
        nearest free task, rounds, and the shares of rounds and claims identical to the
        greedy assignment on the same snapshot."""
        return self.decision_stats.summary()

    def decide(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> Decision:
        """The claims, messages and retirements for this decision point."""
        if self.team is None:
            raise RuntimeError(f"{type(self).__name__}.reset(team) must be called before "
                               "decide()")
        snap = snapshot(self.team.agents, observations, infos)
        if snap is None:
            return Decision()
        snap = self._scenario(snap)
        decision = self._retire_useless(snap, self._decide(snap))
        actions = decision.actions
        self.decision_stats.record(snap, actions.assignment if isinstance(actions, Claims)
                                   else assignment_of(actions, snap.agents))
        return decision

    def _scenario(self, snap: Snapshot) -> Snapshot:
        """The snapshot as the episode's objective and deadlines shape it: under a weighted
        objective (``team.objective`` not ``"makespan"``) and ``priority_aware``, weighted
        by the tasks' priorities to the power :data:`PRIORITY_EXPONENT`
        (:attr:`Snapshot.weights`); with tasks that leave the board
        at their deadline (``team.expired == "remove"``), a pair is eligible only if the
        robot, driving straight at ``team.speed`` and inspecting for ``team.dwell_time``,
        could finish before the deadline (a lower bound on the time it needs: a task it
        cannot reach in time is no use to it). In a team of mixed speeds (``team.speeds``)
        the snapshot carries them (:attr:`Snapshot.speeds`: costs become travel times),
        whether or not the allocator is priority-aware. Priority-blind (``priority_aware=False``):
        the snapshot as the thesis's allocators see it, deadlines and all."""
        team, b = self.team, snap.board
        assert team is not None
        speeds = None if team.speeds is None else np.asarray(team.speeds, dtype=float)
        weights = None
        if (self.priority_aware and team.objective != "makespan"
                and b.priority is not None):
            weights = b.priority ** PRIORITY_EXPONENT
        eligible = snap.eligible
        if (self.priority_aware and team.expired == "remove" and b.deadline is not None
                and np.isfinite(b.deadline).any()):
            need = snap.dist / (team.speed if speeds is None else speeds[:, None]) \
                + team.dwell_time
            eligible = eligible & (b.time + need < b.deadline[None, :])
        if weights is None and speeds is None and eligible is snap.eligible:
            return snap
        return replace(snap, weights=weights, speeds=speeds, eligible=eligible)

    def _retire_useless(self, snap: Snapshot, decision: Decision) -> Decision:
        """Add the free robots that can inspect nothing more to ``decision.retire`` under
        ``"when_useless"`` (they are only there when the env does not retire them itself)."""
        b = snap.board
        if self.retire != "when_useless" or b.more_arrivals:
            return decision
        todo = b.on_board[None, :] & ~b.inspected
        if b.able is not None:
            todo &= b.able  # a task it lacks the sensor for is no work of its own
        useless = snap.free & snap.reported & ~todo.any(axis=1)
        extra = tuple(snap.agents[r] for r in np.flatnonzero(useless)
                      if snap.agents[r] not in decision.retire
                      and snap.agents[r] not in decision.actions)
        return replace(decision, retire=decision.retire + extra) if extra else decision

    @abstractmethod
    def _decide(self, snap: Snapshot) -> Decision:
        """The decision at a point where some agent reported."""

    def __repr__(self) -> str:
        blind = "" if self.priority_aware else ", priority_aware=False"
        return f"{type(self).__name__}(retire={self.retire!r}{blind})"


def round_messages(agents: Sequence[str], bids: np.ndarray, assignment: np.ndarray
                   ) -> tuple[Broadcast, ...]:
    """The BID broadcasts (``bids[r]`` copies from robot r) and one ACCEPT per winner of an
    allocation round; ``bids`` and ``assignment`` are (m,) over ``agents``."""
    out = [Broadcast(agents[r], BID, int(bids[r])) for r in np.flatnonzero(bids > 0)]
    out += [Broadcast(agents[r], ACCEPT) for r in np.flatnonzero(assignment >= 0)]
    return tuple(out)
