"""The distributed planner's robot: lookahead's planner on the robot's own belief, its next
claim announced as a bid (:class:`PlannerRobot`).

One robot's handlers, at every step it is woken for (a message, its timer, its own event):

1. **What it heard.** A teammate's ``BID (task, value)`` is its announced next claim (the
   task its own plan starts with, ``value`` its distance to it, m), kept for
   ``intent_ttl`` bid windows while the teammate is believed free; an ``ACCEPT`` or a
   ``PERFORMED`` from it ends it (the belief shows the claim). A teammate's ``INSPECTED``
   lists every task it has inspected: what the robot's belief missed of them (a lost
   ``PERFORMED``) is added to its board (:func:`with_reports`: the inspection, the task's
   remaining count, or its completion, that follows, and the end of the reporter's hold).
   Everything else it knows is its belief of the board
   (:class:`~policies.common.protocol.RobotView`): tasks it was told of, inspections it
   heard of, teammates' claims and last broadcast poses.
2. **Its planning board** is that belief with every teammate's announced claim taken as
   made (the teammate holds the task, from its broadcast pose): the lowest bid per task
   (ties: the lower robot index), unless this robot's own standing bid for that task is
   lower. So what teammates plan to do next is in the plan, and two robots announcing one
   task yield as greedy's chain does (the nearest keeps it).
3. **Planning**, only while free, and only when the planning board changed since its last
   plan (a claim, an inspection, a task, a teammate lost or announcing), its bid was beaten,
   or ``patience`` windows passed: lookahead's planner (:class:`~policies.lookahead.
   LookaheadAllocator`'s construction, repair and annealing) plans the whole team's
   remaining episode on the planning board; the plan is kept and repaired across the
   robot's plans.
4. **Stalls.** A teammate believed free whose list in this robot's plan starts with an open
   task it has not claimed for ``stall`` bid windows will not claim it (its belief differs;
   most often it inspected the task and the news was lost): the planning board takes the
   task as inspected by it until the task is claimed or complete, so that the plan gives it
   to someone else (without this, beliefs that disagree on who inspected a task could each
   plan its last inspection for another robot, and nobody would go).
5. **Announcing and claiming.** If its plan starts with a task it may claim (its belief),
   it broadcasts ``BID (task, distance)`` and claims the task ``settle`` bid windows later,
   if by then no teammate announced a lower bid for it and its belief still lets it claim
   it (the claim's ``ACCEPT`` goes out with it); else it plans again. A plan that starts
   with a held task, or with nothing, waits (as lookahead's robots do).

**Its budget**, counted, never timed: each plan is one of lookahead's decisions with the
robot's step budgets (``robot_plan_iterations`` steps for its first plan,
``robot_iterations`` for the others, scaled down above ``budget_team`` robots in play) and
at most ``robot_work`` work units of annealing (:class:`~policies.lookahead.anneal.Work`);
:attr:`PlannerRobot.work` counts them over the episode, :attr:`PlannerRobot.plans` the
plans. **Its messages**: at most one BID per plan, and plans happen at most once per step,
so within a bid window a robot sends at most ``window / control period`` bids, each with at
most one ``INSPECTED`` (and one more after each inspection); the declared
:meth:`PlannerRobot.window_budget` (``2 (m + n) + 8``) holds it anyway.

A lost message costs what it costs any allocator: a teammate that missed a bid may claim the
same task (a conflict the world resolves at the task), one that missed a claim plans as if
the task were open until a pose broadcast (which carries the held task) says otherwise.
**Reports** (``report_inspections``, on by default): a lost ``PERFORMED`` used to cost most:
at loss 0.2 the teammates planned inspections already made, or of tasks already complete,
until the announcer's next re-broadcast (on 20 of the shipped worlds with 10 robots, dplan
took 95.7 s on average, 84.8 s with ``PERFORMED`` alone exempt from the loss, and about as
before with ``BID``, ``TEAMPLAN``, ``ACCEPT`` or the poses exempt). So a robot also sends an
``INSPECTED`` message listing every task it has inspected, right after each of its
inspections (beside the ``PERFORMED``) and with every ``BID``: an inspection stays unknown
to a teammate only while every one of these copies to it is lost.
"""

from __future__ import annotations

import math
import random
import zlib
from dataclasses import dataclass, replace

import numpy as np

from mrta_env import BoardView, Status
from mrta_env.sim.messages import ACCEPT, PERFORMED

from ..common.messages import BID
from ..common.protocol import RobotAct, RobotProtocol, RobotView
from ..common.snapshot import Snapshot
from ..interface import TeamSpec
from ..lookahead import LookaheadAllocator
from ..lookahead.anneal import Work
from .allocator import DistributedPlanner
from .messages import INSPECTED, TAIL_LIMIT, TEAMPLAN, decode, encode, inspected

__all__ = ["BeliefPlanner", "Intent", "PlannerRobot", "dplan_robot", "planning_board",
           "with_reports"]


@dataclass(frozen=True)
class Intent:
    """An announced next claim: ``task``, ``value`` (the announcer's distance to it, m),
    heard or said at ``time`` (s)."""

    task: int
    value: float
    time: float


class BeliefPlanner(LookaheadAllocator):
    """Lookahead's planner as a robot runs it: :meth:`plan_team` gives the whole team's plan for
    a snapshot of the robot's planning board (the construction or the repaired previous
    plan, then the annealing under the step and work budgets), and :meth:`claimed` takes a
    claim out of it."""

    def plan_team(self, snap: Snapshot, seed: int | None = None) -> list[list[int]]:
        """One ordered task list per robot, planned on ``snap`` (see the class); ``seed``
        reseeds the annealing's draws first (None: they go on from the last plan's)."""
        assert self.team is not None, "reset(team) first"
        if seed is not None:
            self._rnd = random.Random(seed)
        self.plan = self.team_plan(snap)[1]
        return self.plan

    def claimed(self, robot: int, task: int) -> None:
        """``robot`` claimed ``task``, the head of its list: the plan goes on from there."""
        if self.plan is not None and self.plan[robot][:1] == [task]:
            self.plan[robot] = self.plan[robot][1:]


def planning_board(board: BoardView, me: int, intents: dict[int, Intent],
                   mine: Intent | None) -> BoardView:
    """``board`` (a belief) with the teammates' announced claims taken as made: per task
    the lowest announced value (ties: the lower robot), from teammates believed free, for a
    task open in the belief and not inspected by the announcer, unless ``mine`` (this
    robot's standing announcement) is lower for that task."""
    best: dict[int, tuple[float, int]] = {}
    status = np.asarray(board.status)
    for s, it in intents.items():
        j = it.task
        if (s == me or status[s] != Status.FREE or not board.on_board[j]
                or board.assigned[j] >= 0 or board.inspected[s, j]):
            continue
        key = (it.value, s)
        if j not in best or key < best[j]:
            best[j] = key
    if mine is not None and mine.task in best and (mine.value, me) < best[mine.task]:
        del best[mine.task]
    if not best:
        return board
    status, task, assigned = status.copy(), np.asarray(board.task).copy(), \
        np.asarray(board.assigned).copy()
    for j, (_, s) in best.items():
        status[s], task[s], assigned[j] = Status.ASSIGNED, j, s
    return replace(board, status=status, task=task, assigned=assigned)


def with_reports(board: BoardView, told: dict[int, frozenset[int]]) -> BoardView:
    """``board`` (a belief) with the inspections the teammates reported (``told``:
    teammate -> the tasks its ``INSPECTED`` messages listed) added: each is inspected by
    its reporter, a task's remaining count is at most its required count less its known
    inspectors, a task with none remaining is complete (off the board, unheld), and a
    reporter believed to hold a task it reports inspecting is free."""
    inspected = np.asarray(board.inspected, dtype=bool)
    rows = [(s, j) for s, tasks in told.items() for j in tasks if not inspected[s, j]]
    if not rows:
        return board
    inspected = inspected.copy()
    for s, j in rows:
        inspected[s, j] = True
    arrived = np.asarray(board.on_board) | np.asarray(board.complete)
    remaining = np.where(arrived, np.minimum(
        board.remaining, np.maximum(np.asarray(board.required) - inspected.sum(axis=0), 0)),
        board.remaining)
    done = arrived & (remaining == 0)
    on_board = np.asarray(board.on_board) & ~done
    complete = np.asarray(board.complete) | done
    assigned = np.where(done, -1, board.assigned)
    # a teammate that reports inspecting the task it is believed to hold holds it no more
    status, task = np.asarray(board.status).copy(), np.asarray(board.task).copy()
    for s, j in rows:
        if task[s] == j and status[s] in (Status.ASSIGNED, Status.INSPECTING):
            status[s], task[s] = Status.FREE, -1
            if assigned[j] == s:
                assigned[j] = -1
    return replace(board, inspected=inspected, remaining=remaining, on_board=on_board,
                   complete=complete, assigned=assigned, status=status, task=task)


def _snapshot(agents: tuple[str, ...], board: BoardView, me: int, mask: np.ndarray
              ) -> Snapshot:
    """The planner's snapshot of a planning board: every robot believed in play reports;
    a free one may claim what is open in the board and not inspected by it (this robot:
    its own action mask, less what the board has others hold)."""
    status = np.asarray(board.status)
    playing = status <= Status.INSPECTING
    open_ = np.asarray(board.on_board) & (np.asarray(board.assigned) < 0)
    eligible = ((status == Status.FREE) & playing)[:, None] & open_[None, :] \
        & ~np.asarray(board.inspected, dtype=bool)
    eligible[me] = np.asarray(mask, dtype=bool) & open_ & (status[me] == Status.FREE)
    return Snapshot(board=board, agents=agents, robot_xy=np.asarray(board.poses)[:, :2],
                    task_xy=board.task_xy, eligible=eligible, inspections=(),
                    reported=playing)


def _fingerprint(board: BoardView) -> bytes:
    """What of a planning board a plan depends on, but the poses: tasks, inspections,
    holders, statuses."""
    parts = (board.on_board, board.remaining, board.assigned, board.status, board.task,
             board.inspected, board.required)
    return b"".join(np.ascontiguousarray(p).tobytes() for p in parts)


class PlannerRobot(RobotProtocol):
    """One robot of the distributed planner (see the module docstring): ``team`` its
    team, ``config`` the :class:`~policies.dplan.allocator.DistributedPlanner` whose
    options it runs, ``rng`` its own generator (its planner's seed)."""

    def __init__(self, index: int, team: TeamSpec, config: DistributedPlanner,
                 rng: np.random.Generator) -> None:
        super().__init__(index, len(team.agents), rng)
        self.agents = tuple(team.agents)
        self.settle = config.settle
        self.intent_ttl = config.intent_ttl
        self.patience = config.patience
        self.shared_draws = config.shared_draws
        self.stall = config.stall
        self.report = config.report_inspections
        self.told: dict[int, frozenset[int]] = {}  # teammate -> the tasks it reported
        self._inspected: list[int] = []  # my inspections, in the order I made them
        self._reported = 0  # how many of them I had made when I last sent INSPECTED
        self.skipped = 0  # the most stalls skipped at once
        self._waiting: dict[tuple[int, int], float] = {}  # (teammate, task) -> since (s)
        self._skips: set[tuple[int, int]] = set()  # (teammate, task) planned around
        self.planner = BeliefPlanner(**config.planner_options())
        self.planner.reset(team, seed=int(rng.integers(2 ** 63)))
        self.intents: dict[int, Intent] = {}
        self.mine: Intent | None = None
        self.round = 0
        self.plans = 0
        self.claims = 0
        self.yielded = 0
        self.adopted = 0
        self._adopted_now = False  # a teammate's plan came in this step
        self._share: list[tuple] = []  # the team plan to send with my claim
        self._seen: bytes | None = None  # the planning board of the last plan
        self._plan_time = -math.inf  # when my planner's plan was made (s), here or sent
        self._planned_at = -math.inf

    @property
    def work(self) -> Work:
        """The planning work of the episode so far (counted)."""
        return self.planner.work_total

    def window_budget(self, n: int) -> int:
        """``2 (m + n) + 8``: a robot sends one BID per plan that starts with a claimable
        task, at most one per step, each with its ``INSPECTED``; the rest of a window's
        messages wait."""
        return 2 * (self.m + n) + 8

    # ----------------------------------------------------------------- the step
    def act(self, view: RobotView) -> RobotAct:
        if int(view.board.status[self.index]) > Status.INSPECTING:
            return RobotAct(wake=math.inf)
        self._adopted_now = False
        self._hear(view)
        if self.told:
            board = with_reports(view.board, self.told)
            if board is not view.board:
                view = replace(view, board=board, mask=np.asarray(view.mask, dtype=bool)
                               & np.asarray(board.on_board)
                               & ~np.asarray(board.inspected[self.index], dtype=bool))
        out = self._decide(view)
        if self.report:
            self._report(view, out)
        return out

    def _report(self, view: RobotView, out: RobotAct) -> None:
        """Add my ``INSPECTED`` (every task I inspected) to ``out`` when I inspected
        something since I last sent it, or when ``out`` carries a bid."""
        mine = self._inspected
        known = set(mine)
        mine += [j for j in np.flatnonzero(view.board.inspected[self.index]).tolist()
                 if j not in known]
        if len(mine) > self._reported or any(k is BID for k, _, _ in out.messages):
            if mine:  # the latest TAIL_LIMIT (a tail's most)
                out.messages.append((INSPECTED, (tuple(mine[-TAIL_LIMIT:]),), None))
            self._reported = len(mine)

    def _decide(self, view: RobotView) -> RobotAct:
        """The step's act on ``view`` (the belief with the teammates' reports)."""
        b = view.board
        if not view.free:
            self.mine = None
            return RobotAct(wake=math.inf)  # woken again by its own inspection or refusal
        w = view.bid_window
        mine = self.mine
        if mine is not None:
            beaten = self._beaten(view, mine)
            if not beaten and view.time + 1e-9 >= mine.time + self.settle * w:
                return self._claim(mine.task)
            if not beaten:
                return RobotAct(wake=mine.time + self.settle * w)
            self.mine = None
            self.yielded += 1
        if not view.mask.any():
            return RobotAct()  # nothing to claim now: mail (or the timer set) wakes me
        board = self.skip_stalls(view, planning_board(b, self.index, self.intents, None))
        # news is a change of the belief (not of the teammates' bids: their claims, with
        # their plans, follow within the settle time)
        seen = _fingerprint(b) + np.packbits(view.mask).tobytes()
        if self._adopted_now:
            # a teammate's plan, made since the news that came with it: follow it
            self._seen, self._planned_at = seen, view.time
            return self._announce(view, board, self.planner.plan, share=False)
        due = self._planned_at + self.patience * w
        if seen == self._seen and view.time + 1e-9 < due:
            return RobotAct(wake=due if self._work_left(view) else math.inf)
        return self._plan(view, board, seen)

    def skip_stalls(self, view: RobotView, board: BoardView) -> BoardView:
        """``board`` with the stalls skipped: a teammate believed free whose list in my plan
        starts with a task open in my belief, and that has not claimed it for ``stall``
        windows, will not (its belief differs: most often it has inspected the task, and
        my belief missed the news); my planning board takes it as inspected by that
        teammate, until the task is claimed or complete (beliefs that disagree on who
        inspected what could otherwise each plan the last inspection for someone else)."""
        now, plan = view.time, self.planner.plan
        status = np.asarray(board.status)
        open_ = np.asarray(board.on_board) & (np.asarray(board.assigned) < 0)
        inspected = np.asarray(board.inspected, dtype=bool)
        current = set()
        if plan is not None and len(plan) == self.m:
            for r, mine in enumerate(plan):
                if r != self.index and mine and status[r] == Status.FREE \
                        and open_[mine[0]] and not inspected[r, mine[0]]:
                    current.add((r, mine[0]))
        self._waiting = {k: self._waiting.get(k, now) for k in current}
        limit = self.stall * view.bid_window
        self._skips |= {k for k, since in self._waiting.items() if now - since >= limit - 1e-9}
        self._skips = {(r, j) for r, j in self._skips if open_[j]}
        if not self._skips:
            return board
        inspected = inspected.copy()
        for r, j in self._skips:
            inspected[r, j] = True
        self.skipped = max(self.skipped, len(self._skips))
        return replace(board, inspected=inspected)

    def _hear(self, view: RobotView) -> None:
        """Keep the teammates' announced claims (see the module docstring, 1)."""
        for msg in view.inbox:
            if msg.kind == BID.name and msg.sender != self.index:
                task = int(msg.payload[0])
                if task < len(view.mask):
                    self.intents[msg.sender] = Intent(task, float(msg.payload[1]), msg.sent)
                else:
                    self.intents.pop(msg.sender, None)
            elif msg.kind in (ACCEPT.name, PERFORMED.name):
                self.intents.pop(msg.sender, None)
            elif msg.kind == TEAMPLAN.name and msg.sent > self._plan_time:
                self._adopt(decode(msg.payload, self.m, len(view.mask)), msg.sent)
            elif msg.kind == INSPECTED.name and msg.sender != self.index:
                self.told[msg.sender] = self.told.get(msg.sender, frozenset()) \
                    | inspected(msg.payload, len(view.mask))
        oldest = view.time - self.intent_ttl * view.bid_window - 1e-9
        status = np.asarray(view.board.status)
        self.intents = {s: it for s, it in self.intents.items()
                        if it.time >= oldest and status[s] == Status.FREE}

    def _adopt(self, lists: dict[int, list[int]], sent: float) -> None:
        """A teammate's team plan, newer than mine: my planner goes on from its lists (the
        next plan repairs them for my belief)."""
        plan = self.planner.plan
        plan = [[] for _ in range(self.m)] if plan is None else [x[:] for x in plan]
        for r, mine in lists.items():
            plan[r] = mine
        self.planner.plan = plan
        self._plan_time = sent
        self._adopted_now = True
        self.adopted += 1

    def _beaten(self, view: RobotView, mine: Intent) -> bool:
        """Whether my announced claim no longer stands: my belief no longer lets me claim
        the task, or a teammate announced a lower bid for it (ties: the lower index)."""
        if not view.mask[mine.task]:
            return True
        return any(it.task == mine.task and (it.value, s) < (mine.value, self.index)
                   for s, it in self.intents.items())

    def _work_left(self, view: RobotView) -> bool:
        """Whether some task in my belief is open to me or may become so."""
        b = view.board
        return bool((np.asarray(b.on_board) & ~np.asarray(b.inspected[self.index])).any()
                    or b.more_arrivals)

    def _plan(self, view: RobotView, board: BoardView, seen: bytes) -> RobotAct:
        """Plan on ``board``; announce the head of my list when I may claim it."""
        snap = _snapshot(self.agents, board, self.index, view.mask)
        seed = zlib.crc32(seen + np.float64(view.time).tobytes()) if self.shared_draws \
            else None
        lists = self.planner.plan_team(snap, seed)
        self.plans += 1
        self._seen, self._planned_at, self._plan_time = seen, view.time, view.time
        return self._announce(view, board, lists, share=True)

    def _announce(self, view: RobotView, board: BoardView, lists: list[list[int]] | None,
                  share: bool) -> RobotAct:
        """Announce the head of my list in ``lists`` when I may claim it (``share``: with
        the team plan), else wait."""
        mine = lists[self.index] if lists is not None and len(lists) == self.m else []
        head = mine[0] if mine else -1
        w = view.bid_window
        wake = view.time + self.patience * w if self._work_left(view) else math.inf
        if head < 0 or not view.mask[head] or board.assigned[head] >= 0:
            return RobotAct(wake=wake)  # the plan has me wait (or do nothing)
        value = float(np.hypot(*(np.asarray(view.xy, float) - board.task_xy[head])))
        self.round += 1
        self.mine = Intent(head, value, view.time)
        self._share = [(TEAMPLAN, p, None) for p in encode(lists)] if share else []
        if self.settle == 0:
            return self._claim(head)
        return RobotAct(messages=[(BID, (head, value), self.round % 256)],
                        wake=view.time + self.settle * w)

    def _claim(self, task: int) -> RobotAct:
        """Claim ``task``; the team plan it came from goes out with the claim's ACCEPT."""
        self.planner.claimed(self.index, task)
        self.mine = None
        self.claims += 1
        share, self._share = self._share, []
        return RobotAct(claim=task, messages=share, wake=math.inf)


def dplan_robot(allocator: DistributedPlanner, index: int, team: TeamSpec,
                rng: np.random.Generator) -> PlannerRobot:
    """Robot ``index``'s protocol with ``allocator``'s options (the spec's robot factory)."""
    return PlannerRobot(index, team, allocator, rng)
