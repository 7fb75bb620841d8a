"""What a scripted allocator's decisions looked like over an episode: a claims log and the
agreement with the greedy assignment on the same snapshots.

:class:`DecisionStats` is filled by :meth:`policies.common.snapshot.SnapshotAllocator.decide` at
every decision point and summarised by :meth:`DecisionStats.summary` into the plain numbers
that :meth:`SnapshotAllocator.stats` returns (the evaluation merges them into its run rows).

Definitions:

- A **claim** is a robot's claim of a task in a decision. Its log record holds the claimer's
  straight-line distance (m, from its GPS position) to the claimed task, to its nearest
  eligible task (by the action mask), and to its nearest *free* task: eligible and not claimed
  by another robot in the same decision (those went to other robots in the bid chain).
- A claim **skips** the nearest task when a free task is nearer than the claimed one by more
  than ``SKIP_TOLERANCE``. The greedy allocator (Algorithm 2) never skips by construction:
  when it awards a robot its task, that pair is the closest of every pair still open.
- A **round** is a decision point where some robot had an eligible task. A round is **as
  greedy** when the allocator's claims are exactly those of the greedy assignment
  (:func:`policies.common.matching.greedy_matching` over the distances) on the same snapshot; a
  claim is as greedy when greedy gives that robot that task too.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import numpy as np

from .matching import distances

__all__ = ["SKIP_TOLERANCE", "STAT_COLUMNS", "ClaimRecord", "DecisionPoint", "DecisionStats",
           "claim_records", "skip_share"]

SKIP_TOLERANCE = 1e-3  # m: a free task nearer than the claimed one by more than this skips it
# what :meth:`DecisionStats.summary` returns, in this order
STAT_COLUMNS = ("claims", "skip_share", "rounds", "rounds_as_greedy", "claims_as_greedy")


class DecisionPoint(Protocol):
    """What the statistics read of a decision (a :class:`~policies.common.snapshot.Snapshot`
    has it): ``robot_xy`` (m, 2) and ``task_xy`` (n, 2) m, ``eligible`` (m, n) bool,
    ``board`` (its ``time`` s and ``on_board`` (n,) bool), ``dist`` (m, n) their distances
    (m), ``cost`` (m, n) the key that greedy ranks the pairs by (the distances, unless the
    point is weighted) and ``greedy`` the greedy assignment's round on them."""

    robot_xy: np.ndarray
    task_xy: np.ndarray
    eligible: np.ndarray
    board: Any
    dist: np.ndarray
    cost: np.ndarray
    greedy: Any


@dataclass(frozen=True)
class ClaimRecord:
    """One claim: at ``time`` (s) ``robot`` claimed ``task`` at ``distance`` (m); its nearest
    eligible task was ``nearest`` m away, its nearest free one (eligible, not claimed by
    another robot in this decision) ``nearest_free`` m; it had ``options`` eligible tasks
    while ``tasks_left`` tasks were on the board."""

    time: float
    robot: int
    task: int
    distance: float
    nearest: float
    nearest_free: float
    options: int
    tasks_left: int

    @property
    def skips(self) -> bool:
        """True when a free task was nearer than the claimed one (beyond the tolerance)."""
        return self.distance > self.nearest_free + SKIP_TOLERANCE


def claim_records(snap: DecisionPoint, assignment: np.ndarray,
                  dist: np.ndarray | None = None) -> list[ClaimRecord]:
    """The records of the claims ``assignment`` ((m,) task or -1) makes at ``snap``; a claim
    of a task the robot may not claim is not a claim (the env would refuse it) and is left
    out. ``dist`` (m, n) m: the robot-task distances, when the caller has them."""
    claiming = np.flatnonzero(assignment >= 0)
    robots = claiming[snap.eligible[claiming, assignment[claiming]]]
    if not len(robots):
        return []
    d = distances(snap.robot_xy[robots], snap.task_xy) if dist is None else dist[robots]
    claimed = assignment[robots]
    elig = snap.eligible[robots]
    rows = np.arange(len(robots))
    # a claimer's free tasks: those it may claim that no other claimer took in this decision
    free = elig.copy()
    free[:, claimed] = False
    free[rows, claimed] = True
    nearest = np.where(elig, d, np.inf).min(axis=1)
    nearest_free = np.where(free, d, np.inf).min(axis=1)
    options = elig.sum(axis=1)
    left = int(snap.board.on_board.sum())
    time = float(snap.board.time)
    return [ClaimRecord(time=time, robot=int(r), task=int(t), distance=float(d[k, t]),
                        nearest=float(a), nearest_free=float(b), options=int(o),
                        tasks_left=left)
            for k, (r, t, a, b, o) in enumerate(zip(robots.tolist(), claimed.tolist(),
                                                    nearest.tolist(), nearest_free.tolist(),
                                                    options.tolist()))]


def skip_share(records: Iterable[ClaimRecord]) -> float:
    """Share of the claims that skip the claimer's nearest free task (NaN without claims)."""
    flags = [c.skips for c in records]
    return sum(flags) / len(flags) if flags else math.nan


@dataclass
class DecisionStats:
    """The claims log and greedy agreement of one episode (reset by the allocator)."""

    claims: list[ClaimRecord] = field(default_factory=list)
    rounds: int = 0
    rounds_as_greedy: int = 0
    claims_as_greedy: int = 0

    def record(self, snap: DecisionPoint, assignment: np.ndarray) -> None:
        """Add one decision point: the allocator claimed ``assignment`` ((m,) task or -1);
        greedy's assignment on the same point (closest pairs first) is its yardstick."""
        eligible = snap.eligible
        rows = np.flatnonzero(eligible.any(axis=1))
        if not len(rows):
            return
        if len(rows) == 1:  # most decision points: one robot may claim
            self._record_one(snap, int(rows[0]), int(assignment[rows[0]]))
            return
        dist = snap.dist
        records = claim_records(snap, assignment, dist)
        mine = np.full(len(assignment), -1, dtype=np.int64)
        for c in records:
            mine[c.robot] = c.task
        greedy = snap.greedy.assignment
        self.rounds += 1
        self.rounds_as_greedy += bool(np.array_equal(mine, greedy))
        self.claims_as_greedy += sum(int(greedy[c.robot] == c.task) for c in records)
        self.claims.extend(records)

    def _record_one(self, snap: DecisionPoint, robot: int, task: int) -> None:
        """:meth:`record` where only ``robot`` has eligible tasks (it claimed ``task``, or
        -1): the same counts and record from its row alone. Greedy gives it its best
        eligible task by the snapshot's cost (ties to the lower index, as
        :func:`~policies.common.matching.greedy_matching` does); no other robot's claim is
        a claim, so its nearest free task is its nearest eligible one."""
        row = snap.eligible[robot]
        key = np.where(row, snap.cost[robot], np.inf)
        best = int(key.argmin())
        greedy = best if math.isfinite(key[best]) else -1
        self.rounds += 1
        claimed = task >= 0 and bool(row[task])
        mine = task if claimed else -1
        self.rounds_as_greedy += mine == greedy
        if not claimed:
            return
        self.claims_as_greedy += greedy == task
        d = snap.dist[robot]
        nearest = float(np.where(row, d, np.inf).min())
        self.claims.append(ClaimRecord(time=float(snap.board.time), robot=robot, task=task,
                                       distance=float(d[task]), nearest=nearest,
                                       nearest_free=nearest, options=int(row.sum()),
                                       tasks_left=int(snap.board.on_board.sum())))

    def summary(self) -> dict[str, float | int]:
        """:data:`STAT_COLUMNS`: claim and round counts, the skip share, the shares of rounds
        and claims as greedy's (NaN where there is nothing to count)."""
        n = len(self.claims)
        return {"claims": n, "skip_share": skip_share(self.claims), "rounds": self.rounds,
                "rounds_as_greedy": (self.rounds_as_greedy / self.rounds if self.rounds
                                     else math.nan),
                "claims_as_greedy": self.claims_as_greedy / n if n else math.nan}

    def log(self) -> list[dict[str, float | int]]:
        """The claims log as plain dicts (JSON-ready)."""
        return [asdict(c) for c in self.claims]


def assignment_of(actions: Mapping[str, int], agents: tuple[str, ...]) -> np.ndarray:
    """(m,) task or -1 from a decision's ``{agent: action}`` (action k claims task k - 1)."""
    index = {a: i for i, a in enumerate(agents)}
    out = np.full(len(agents), -1, dtype=np.int64)
    for agent, action in actions.items():
        if int(action) > 0:
            out[index[agent]] = int(action) - 1
    return out
