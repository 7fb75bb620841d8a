"""CBBA in the ideal mode: the consensus rounds of a complete graph, computed in step.

At every decision point the team runs CBBA afresh on the board (:func:`cbba_problem`,
:func:`complete_graph_cbba`): every robot in play takes part, a busy one planning from where
and when its current task ends; the items are the open inspection slots (a task's remaining
inspections, less the one its holder is on). Rounds are synchronous: every robot extends its
bundle against the winning bids of the last round (phase 1,
:func:`policies.cbba.bundle.build`), then, every robot knowing every bid, each item goes to
its best bid (:func:`policies.cbba.consensus.best_bids`) and each robot releases its items
from the first one it was outbid on (phase 2). It stops when a round changes no bundle
(converged; with diminishing bids it takes at most one round per item won, the sequential
greedy argument of Choi, Brunet and How) or at a deterministic cap of rounds (the state of
the last round is conflict-free: every item has at most one winner).

Tasks a teammate holds are not bid for (unless ``plan_held``: then a robot may plan to leave
for one at its holder's estimated release). Execution: a free robot claims the first task of
its path when the env lets it (the action mask). Two free robots whose paths start with the
same task (two slots of it) cannot both claim it: the one that plans to be done there first
does (ties to the lower index), and CBBA runs again with that claim made (the claimer busy,
the task held), so that the other plans around it rather than wait idle; at most
:data:`PASSES` runs per decision. Each decision point re-runs CBBA: it comes when the board
changes (an inspection, an arrival, a failure) or after ``redecide_after``.

Messages per decision (counted, as in the ideal mode): one ``CBBA`` message per robot per
round in which its bundle changed (its bids and winners; a round's news), in as many parts
as its belief needs (:mod:`policies.cbba.messages`), one ACCEPT per claim and one
PERFORMED per inspection. (The ideal radio counts a message of a kind with a tail at its
empty-tail size: the bytes of the distributed mode are the ones to read.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from mrta_env import BoardView, Status

from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Broadcast, Decision
from .bundle import NOBODY, Bundle, build, first_outbid, release_from
from .consensus import best_bids
from .messages import CBBA, capacity, ranges
from .path import HORIZON, PathModel

__all__ = ["CBBAAllocator", "CBBAProblem", "CBBAResult", "cbba_problem",
           "complete_graph_cbba", "release_times", "with_claims"]

MAX_BUNDLE = 6  # items a bundle holds by default
PASSES = 3  # CBBA runs per decision at most (again after a claim conflict)


@dataclass(frozen=True)
class CBBAProblem:
    """CBBA at one decision: ``models`` robot -> its :class:`PathModel` (the robots that take
    part), ``allowed`` (m, n) bool the tasks each may bid for, ``open_items`` (n * slots,)
    bool the slots to win, ``slots`` per task."""

    models: dict[int, PathModel]
    allowed: np.ndarray
    open_items: np.ndarray
    slots: int

    @property
    def tasks(self) -> int:
        """Task slots of the board (n)."""
        return self.allowed.shape[1]


@dataclass(frozen=True)
class CBBAResult:
    """The converged (or capped) state: ``bundles`` robot -> :class:`Bundle`, ``y``/``z``
    the winning bids and winners (n * slots,), ``rounds`` run, ``converged`` (False: the
    cap stopped it), ``sends`` robot -> CBBA broadcasts (rounds its bundle changed)."""

    bundles: dict[int, Bundle]
    y: np.ndarray
    z: np.ndarray
    rounds: int
    converged: bool
    sends: dict[int, int]


def release_times(board, speed: float, dwell: float) -> np.ndarray:
    """(n,) s: when each held task is free again: its holder's straight-line arrival (from
    its GPS pose, at ``speed`` m/s) plus ``dwell`` s, or ``dwell`` s from now for a holder
    inspecting; -inf for a task nobody holds. ``board`` is a board view (the truth or a
    belief)."""
    n = len(board.remaining)
    out = np.full(n, -np.inf)
    now = float(board.time)
    for j in np.flatnonzero(board.assigned >= 0).tolist():
        h = int(board.assigned[j])
        if int(board.status[h]) == Status.INSPECTING:
            out[j] = now + dwell
        else:
            d = math.hypot(*(board.poses[h, :2] - board.task_xy[j]))
            out[j] = now + d / speed + dwell
    return out


def cbba_problem(b: BoardView, reported: np.ndarray, speed: float, dwell: float,
                 horizon: float = HORIZON, plan_held: bool = False) -> CBBAProblem:
    """The CBBA problem of an ideal decision point on board ``b`` (the robots in play that
    ``reported`` (m,) bool take part; see the module docstring); ``plan_held``: robots bid
    for the open slots of tasks a teammate holds too (planning to leave at its release)."""
    m, n = len(b.status), len(b.remaining)
    slots = max(m, 1)
    release = release_times(b, speed, dwell)
    held = b.assigned >= 0
    open_count = np.where(b.on_board, np.maximum(b.remaining - held, 0), 0)
    open_items = (np.arange(slots)[None, :] < open_count[:, None]).reshape(-1)
    status = np.asarray(b.status)
    models: dict[int, PathModel] = {}
    allowed = np.zeros((m, n), dtype=bool)
    for r in range(m):
        if not reported[r] or status[r] > Status.INSPECTING:
            continue
        task = int(b.task[r]) if status[r] != Status.FREE else -1
        if task >= 0:  # busy: plan from where and when its task ends
            start_xy, start = b.task_xy[task], float(release[task])
        else:
            start_xy, start = b.poses[r, :2], float(b.time)
        models[r] = PathModel(start_xy=np.asarray(start_xy, float), start_time=start,
                              task_xy=b.task_xy, release=release, speed=speed, dwell=dwell,
                              horizon=horizon)
        allowed[r] = (open_count > 0) & ~b.inspected[r] & (b.assigned != r)
        if not plan_held:
            allowed[r] &= b.assigned < 0
    return CBBAProblem(models, allowed, open_items, slots)


def complete_graph_cbba(problem: CBBAProblem, max_bundle: int = MAX_BUNDLE,
                        max_rounds: int | None = None) -> CBBAResult:
    """Synchronous CBBA on a complete graph (see the module docstring); ``max_rounds``
    (None: twice the open items plus the robots, plus one) caps the rounds."""
    size = problem.tasks * problem.slots
    y = np.zeros(size)
    z = np.full(size, NOBODY, dtype=np.int64)
    robots = sorted(problem.models)
    bundles = {r: Bundle(r, problem.slots) for r in robots}
    sends = dict.fromkeys(robots, 0)
    cap = (2 * int(problem.open_items.sum()) + len(robots) + 1 if max_rounds is None
           else int(max_rounds))
    rounds, converged = 0, False
    # a robot whose bundle did not change since its last build, with no item of a task it
    # may bid for easier to win since (a lower winning bid, or another winner at the same
    # bid), would build the same again: it is skipped
    stale: set[int] = set()
    easier = np.ones(size, dtype=bool)
    items_of = problem.allowed[:, :, None].repeat(problem.slots, axis=2).reshape(
        len(problem.allowed), size)
    while rounds < cap:
        rounds += 1
        changed = set()
        for r in robots:  # phase 1, every robot against the last round's winners
            if r in stale and not (easier & items_of[r]).any():
                continue
            if build(bundles[r], problem.models[r], y, z, problem.open_items,
                     problem.allowed[r], max_bundle):
                changed.add(r)
            stale.add(r)
        items = [it for r in robots for it in bundles[r].items]
        bids = [bundles[r].bids[it] for r in robots for it in bundles[r].items]
        owners = [r for r in robots for _ in bundles[r].items]
        new_y, new_z = best_bids(np.array(items, dtype=np.int64), np.array(bids),
                                 np.array(owners), size)
        for r in robots:  # phase 2's release
            item = first_outbid(bundles[r], new_z)
            if item >= 0:
                release_from(bundles[r], item, new_y, new_z)
                changed.add(r)
                stale.discard(r)
        easier = (new_y < y) | ((new_y == y) & (new_z != z))
        y, z = new_y, new_z
        for r in changed:
            sends[r] += 1
        if not changed:
            converged = True
            break
    return CBBAResult(bundles, y, z, rounds, converged, sends)


class CBBAAllocator(SnapshotAllocator):
    """CBBA over the environment (see :mod:`policies.cbba`). ``max_bundle``: items a
    robot's bundle holds at most; ``horizon`` (s): a slot done at time t is worth
    ``horizon - t``; ``max_rounds``: the cap of consensus rounds per decision (None: by the
    problem's size); ``retire`` as in :class:`~policies.common.snapshot.SnapshotAllocator`
    (default ``"when_useless"``)."""

    name = "cbba"
    default_retire = "when_useless"

    def __init__(self, max_bundle: int = MAX_BUNDLE, horizon: float = HORIZON,
                 max_rounds: int | None = None, plan_held: bool = False,
                 retire: str | None = None) -> None:
        super().__init__(retire=retire)
        if isinstance(max_bundle, bool) or not isinstance(max_bundle, int) or max_bundle < 1:
            raise ValueError(f"max_bundle must be a whole number >= 1, got {max_bundle!r}")
        if not (isinstance(horizon, (int, float)) and math.isfinite(horizon) and horizon > 0):
            raise ValueError(f"horizon must be a time > 0 s, got {horizon!r}")
        if max_rounds is not None and (isinstance(max_rounds, bool)
                                       or not isinstance(max_rounds, int) or max_rounds < 1):
            raise ValueError(f"max_rounds must be a whole number >= 1 or None, got "
                             f"{max_rounds!r}")
        if not isinstance(plan_held, bool):
            raise ValueError(f"plan_held must be True or False, got {plan_held!r}")
        self.max_bundle, self.horizon, self.max_rounds = max_bundle, float(horizon), max_rounds
        self.plan_held = plan_held
        self.last: CBBAResult | None = None

    def _decide(self, snap: Snapshot) -> Decision:
        assert self.team is not None
        if not snap.eligible.any():
            return Decision(messages=snap.performed())
        board, eligible = snap.board, snap.eligible.copy()
        claims: dict[int, int] = {}
        sends: dict[int, int] = {}
        for _ in range(PASSES):
            problem = cbba_problem(board, snap.reported, self.team.speed,
                                   self.team.dwell_time, self.horizon, self.plan_held)
            result = complete_graph_cbba(problem, self.max_bundle, self.max_rounds)
            self.last = result
            won = (result.z != NOBODY).reshape(problem.tasks, problem.slots).sum(axis=1)
            parts = len(ranges(won, capacity(len(snap.agents))))
            for r, count in result.sends.items():
                sends[r] = sends.get(r, 0) + count * parts
            new, lost = self._claims(eligible, problem, result)
            claims.update(new)
            if not lost:
                break
            # a robot lost its first task to a teammate's claim: plan again with the claims
            # made (their holders busy, the tasks held), so that it need not wait idle
            board = with_claims(board, new)
            eligible[list(new), :] = False
            eligible[:, list(new.values())] = False
        assignment = np.full(len(snap.agents), -1, dtype=np.int64)
        for r, task in claims.items():
            assignment[r] = task
        messages = list(snap.performed())
        messages += [Broadcast(snap.agents[r], CBBA, c) for r, c in sorted(sends.items()) if c]
        messages += snap.accepts(assignment)
        return Decision(actions=snap.actions(assignment), messages=tuple(messages))

    @staticmethod
    def _claims(eligible: np.ndarray, problem: CBBAProblem, result: CBBAResult
                ) -> tuple[dict[int, int], bool]:
        """The claims ``{robot: task}``: each robot's first path task, if it may claim it
        now (``eligible`` (m, n): free robots and their claimable tasks); of two wanting one
        task, the one done there first (ties to the lower index); and whether a robot lost
        a task so."""
        best: dict[int, tuple[float, int]] = {}
        lost = False
        for r, bundle in sorted(result.bundles.items()):
            if not bundle.path:
                continue
            task = bundle.path[0] // problem.slots
            if not eligible[r, task]:
                continue  # busy, or the task is held by a teammate: wait for its release
            done = problem.models[r].schedule([task])[0][0]
            if task in best:
                lost = True
            if task not in best or (done, r) < best[task]:
                best[task] = (done, r)
        return {r: task for task, (_, r) in best.items()}, lost


def with_claims(board: BoardView, claims: dict[int, int]) -> BoardView:
    """``board`` with the claims ``{robot: task}`` made: each robot assigned its task."""
    assigned, status, task = board.assigned.copy(), board.status.copy(), board.task.copy()
    for r, j in claims.items():
        assigned[j], status[r], task[r] = r, Status.ASSIGNED, j
    return replace(board, assigned=assigned, status=status, task=task)
