"""CBBA's items and phase 1 (bundle construction), shared by the ideal allocator and the
robot protocol.

**Items.** Each inspection slot of a task is an item that one robot wins: item ``task *
slots + q`` is slot q of the task (``slots`` per task: the team size, since a task needs
distinct robots). Which slots of a task exist is the caller's ``open_items`` mask. A robot
may win at most one slot of a task (distinct robots): phase 1 never offers it a task it
already has in its bundle, and the consensus never makes a robot the winner of an item
unless it bid for it itself.

**Phase 1** (Choi, Brunet and How 2009, Algorithm 3): the robot repeatedly adds to its
bundle the task of best marginal score (:meth:`policies.cbba.path.PathModel.insertion`)
among those it can win, inserting it into its path where that score is reached. It can win
a task when its bid beats the winning bid it believes for some open slot of the task
(:func:`beats`: higher, or equal from a lower robot index); it then takes, of those slots,
the one with the lowest winning bid (ties to the lower slot). Its bid is the marginal score
*warped* to at most the bid of the item it added before (bid warping, after Johnson, Ponda,
Choi and How 2010): so bids never rise along a bundle (diminishing marginal gain), the
condition of CBBA's convergence proof, even where insertion makes a later task cheaper. The
task is still chosen by its true marginal score. It stops at ``max_bundle`` items or when it
can win nothing more (a marginal score <= 0 wins no empty slot).

**Release** (phase 2's last step): when a robot learns it was outbid on an item of its
bundle, it drops that item and every item it added after it (their bids assumed the
dropped one), resetting its belief about the later ones to "no winner"
(:func:`release_from`).

Bids are kept as float32 values (what the radio carries), so that a bid compares equal with
its copy on the air.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .path import PathModel

__all__ = ["COMMITTED", "NOBODY", "Bundle", "beats", "build", "first_outbid", "float32",
           "release_from"]

NOBODY = -1  # winner of an item nobody is believed to win
COMMITTED = 3.0e38  # the bid of an item whose task its robot holds: nobody outbids it
MEMO_PATHS = 256  # paths whose insertion scores a bundle keeps


def float32(value: float) -> float:
    """``value`` rounded to float32 (as the radio carries it)."""
    return float(np.float32(value))


def beats(bid: float, robot: int, y: float, z: int) -> bool:
    """Whether ``robot``'s ``bid`` beats the winning bid ``y`` of winner ``z``
    (:data:`NOBODY`: none): higher, or equal from a lower robot index."""
    if z == NOBODY:
        return bid > 0.0
    return bid > y or (bid == y and robot < z)


@dataclass
class Bundle:
    """One robot's bundle: ``items`` in the order it added them, ``path`` the same items in
    the order it will inspect them, ``bids`` item -> its own bid; ``slots`` per task.
    ``memo`` keeps the last insertion scores (:meth:`gains`)."""

    robot: int
    slots: int
    items: list[int] = field(default_factory=list)
    path: list[int] = field(default_factory=list)
    bids: dict[int, float] = field(default_factory=dict)
    memo: dict = field(default_factory=dict, repr=False, compare=False)

    def tasks(self) -> set[int]:
        """The tasks of its items."""
        return {item // self.slots for item in self.items}

    def path_tasks(self) -> list[int]:
        """The tasks of its path, in order."""
        return [item // self.slots for item in self.path]

    def add(self, item: int, position: int, bid: float) -> None:
        """Append ``item`` to the bundle and insert it at ``position`` of the path."""
        self.items.append(item)
        self.path.insert(position, item)
        self.bids[item] = bid

    def drop(self, item: int) -> None:
        """Remove ``item`` from the bundle and the path."""
        self.items.remove(item)
        self.path.remove(item)
        del self.bids[item]

    def gains(self, model: PathModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(n,) the marginal score of inserting each task into the path under ``model``,
        (n,) the position that gives it, and the tasks by falling score (ties to the lower
        task). Kept (``memo``, by path, for one model at a time): a robot outbid in one
        round often rebuilds the same paths in the next."""
        if self.memo.get("model") is not model:
            self.memo = {"model": model}
        key = tuple(self.path_tasks())
        found = self.memo.get(key)
        if found is None:
            gain, pos = model.insertion(list(key), np.arange(len(model.task_xy)))
            found = (gain, pos, np.argsort(-gain, kind="stable"))
            if len(self.memo) > MEMO_PATHS:
                self.memo = {"model": model}
            self.memo[key] = found
        return found

    def last_bid(self) -> float:
        """The bid of the item added last (inf for an empty bundle)."""
        return self.bids[self.items[-1]] if self.items else np.inf


def build(bundle: Bundle, model: PathModel, y: np.ndarray, z: np.ndarray,
          open_items: np.ndarray, allowed: np.ndarray, max_bundle: int, prefer: int = 0
          ) -> list[tuple[int, float]]:
    """Phase 1: extend ``bundle`` against the believed winning bids ``y`` (N,) and winners
    ``z`` (N,) over the ``open_items`` (N,) bool, with the tasks ``allowed`` (n,) bool for
    this robot (known, open, not inspected by it). Of a task's slots with the same lowest
    winning bid (free ones, say) it takes the ``prefer``-th open one, cyclically (robots that
    bid at once with different ``prefer`` spread over the slots rather than all bid for the
    first). Returns the ``(item, bid)`` pairs added, in order; the caller writes them into
    its belief (the bundle is updated here)."""
    if len(bundle.items) >= max_bundle:
        return []
    q = bundle.slots
    r = bundle.robot
    n = len(allowed)
    open_slots = np.asarray(open_items, dtype=bool).reshape(n, q)
    base = np.asarray(allowed, dtype=bool) & open_slots.any(axis=1)
    for t in bundle.tasks():
        base[t] = False
    added: list[tuple[int, float]] = []
    while len(bundle.items) < max_bundle:
        gain, pos, order = bundle.gains(model)
        cap = bundle.last_bid()
        found = None
        # the best true gain it can win (ties to the lower task), on its cheapest slot
        for task in order.tolist():
            g = float(gain[task])
            if not g > 0.0:
                break  # a bid <= 0 wins nothing
            if not base[task]:
                continue
            bid = float32(min(g, cap))
            item = _winnable_slot(task, q, bid, r, y, z, open_slots[task], prefer)
            if item >= 0:
                found = (task, item, bid)
                break
        if found is None:
            break
        task, item, bid = found
        bundle.add(item, int(pos[task]), bid)
        added.append((item, bid))
        base[task] = False
    return added


def _winnable_slot(task: int, q: int, bid: float, robot: int, y: np.ndarray, z: np.ndarray,
                   open_slots: np.ndarray, prefer: int = 0) -> int:
    """The item of ``task`` that ``bid`` beats with the lowest winning bid now (ties to the
    ``prefer``-th open slot, cyclically), or -1; a slot believed ``robot``'s own is not one
    to take again."""
    best, best_y = -1, np.inf
    slots = np.flatnonzero(open_slots).tolist()
    k = prefer % len(slots) if slots else 0
    for s in slots[k:] + slots[:k]:
        item = task * q + s
        holder = int(z[item])
        if holder == robot:
            continue
        held_at = 0.0 if holder == NOBODY else float(y[item])
        if held_at < best_y and beats(bid, robot, held_at, holder):
            best, best_y = item, held_at
    return best


def release_from(bundle: Bundle, item: int, y: np.ndarray, z: np.ndarray) -> list[int]:
    """Drop ``item`` and every item added after it from ``bundle``; the later ones that the
    belief ``y``/``z`` still gives to this robot are reset there to no winner. Returns the
    items dropped."""
    k = bundle.items.index(item)
    dropped = bundle.items[k:]
    for later in dropped[1:]:
        if z[later] == bundle.robot:
            y[later], z[later] = 0.0, NOBODY
    for it in dropped:
        bundle.drop(it)
    return dropped


def first_outbid(bundle: Bundle, z: np.ndarray) -> int:
    """The first item of the bundle that the belief ``z`` gives to another robot (or to
    nobody), or -1."""
    for item in bundle.items:
        if z[item] != bundle.robot:
            return item
    return -1
