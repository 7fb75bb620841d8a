"""CBBA's phase 2, consensus: the conflict-resolution rules of Choi, Brunet and How (2009,
Table 1) for one received message, and the consensus of a complete graph (every robot
knows every bid at once: the ideal mode).

Robot i receives from robot k, about item j, k's winning bid ``y_kj``, k's winner ``z_kj``
and k's timestamps ``s_k`` (``s_km``: when k last had news from robot m, directly or
relayed). With ``m`` and ``n`` other robots (m, n not i or k, m != n):

| row | k thinks z_kj | i thinks z_ij | i does |
|----:|---------------|---------------|--------|
| 1 | k | i | update if y_kj beats y_ij |
| 2 | k | k | update |
| 3 | k | m | update if s_km > s_im or y_kj beats y_ij |
| 4 | k | none | update |
| 5 | i | i | leave |
| 6 | i | k | reset |
| 7 | i | m | reset if s_km > s_im |
| 8 | i | none | leave |
| 9 | m | i | update if s_km > s_im and y_kj beats y_ij |
| 10 | m | k | update if s_km > s_im, else reset |
| 11 | m | m | update if s_km > s_im |
| 12 | m | n | see below |
| 13 | m | none | update if s_km > s_im |
| 14 | none | i | leave |
| 15 | none | k | update |
| 16 | none | m | update if s_km > s_im |
| 17 | none | none | leave |

Row 12: update if s_km > s_im and s_kn > s_in; else update if s_km > s_im and y_kj beats
y_ij; else reset if s_kn > s_in and s_im > s_km; else leave.
*update*: ``y_ij, z_ij = y_kj, z_kj``; *reset*: ``y_ij, z_ij = 0, none``; *leave*: nothing.
"Beats" is higher, ties to the lower winner index (the paper leaves ties to the reader).
Rows 3, 7 and 16 compare the timestamps of i's winner m. Afterwards i's timestamps merge:
``s_ik`` = the time of receipt, ``s_im = max(s_im, s_km)`` for every other m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bundle import NOBODY

__all__ = ["LEAVE", "RESET", "ROWS", "SCALAR", "UPDATE", "Outcome", "apply", "best_bids",
           "rule", "rules"]

LEAVE, UPDATE, RESET = 0, 1, 2
ROWS = 17  # the rows of Table 1
# Table 1's row by (the sender's category of z_kj, the receiver's of z_ij), see rules();
# a third robot m in both is row 11 (the same m) or 12 (different ones): for the sender's
# categories k, i and none the receiver's "same" and "other" third robot are one row
_ROW_LIST = [[1, 2, 3, 3, 4],
             [5, 6, 7, 7, 8],
             [9, 10, 11, 12, 13],
             [14, 15, 16, 16, 17]]
_ROW = np.array(_ROW_LIST)
SCALAR = 24  # items a message disagrees on, up to which apply() goes item by item


@dataclass(frozen=True)
class Outcome:
    """What one message did to the receiver's belief over its items: ``row`` (k,) the rule
    row (1..17; 0 where sender and receiver agree) and ``action`` (k,) :data:`LEAVE`,
    :data:`UPDATE` or :data:`RESET` for each item it covered, ``changed`` whether any
    winner or winning bid changed."""

    row: np.ndarray
    action: np.ndarray
    changed: bool


def _beats(yk: np.ndarray, zk: np.ndarray, yi: np.ndarray, zi: np.ndarray) -> np.ndarray:
    """Elementwise: bid ``yk`` of winner ``zk`` beats ``yi`` of ``zi`` (higher, ties to the
    lower index; any positive bid beats no winner)."""
    none = zi == NOBODY
    return np.where(none, yk > 0.0, (yk > yi) | ((yk == yi) & (zk < zi)))


def rules(i: int, k: int, yk: np.ndarray, zk: np.ndarray, yi: np.ndarray, zi: np.ndarray,
          sk: np.ndarray, si: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Table 1 for receiver ``i`` and sender ``k`` over a set of items: the sender's bids
    ``yk`` and winners ``zk``, the receiver's ``yi`` and ``zi`` (each (k,)), the sender's and
    the receiver's timestamps ``sk``, ``si`` (m,) s (the receiver's before merging).
    Returns ``(row, action)``, each (k,)."""
    yk, yi = np.asarray(yk, dtype=float), np.asarray(yi, dtype=float)
    zk, zi = np.asarray(zk, dtype=np.int64), np.asarray(zi, dtype=np.int64)
    sk, si = np.asarray(sk, dtype=float), np.asarray(si, dtype=float)
    # whose news is newer: about the sender's winner m (zk) and about the receiver's (zi)
    zk0, zi0 = np.maximum(zk, 0), np.maximum(zi, 0)
    newer_k = sk[zk0] > si[zk0]  # s_km > s_im, m = z_kj
    older_k = si[zk0] > sk[zk0]  # s_im > s_km
    newer_i = sk[zi0] > si[zi0]  # s_kn > s_in, n = z_ij (or m in rows 3, 7, 16)
    bk = _beats(yk, zk, yi, zi)
    # the sender's view of the winner (0: k, 1: i, 2: a third robot m, 3: none) and the
    # receiver's (0: i, 1: k, 2: the same m, 3: another robot n, 4: none) pick the row
    kc = np.where(zk == k, 0, np.where(zk == i, 1, np.where(zk == NOBODY, 3, 2)))
    ic = np.where(zi == i, 0, np.where(zi == k, 1, np.where(zi == NOBODY, 4,
                                                            np.where(zi == zk, 2, 3))))
    row = _ROW[kc, ic]
    action = np.full(len(row), LEAVE, dtype=np.int64)
    upd = ((row == 1) & bk) | (row == 2) | ((row == 3) & (newer_i | bk)) | (row == 4)
    upd |= ((row == 9) & newer_k & bk) | ((row == 10) & newer_k) | ((row == 11) & newer_k)
    upd |= (row == 12) & ((newer_k & newer_i) | (newer_k & bk))
    upd |= ((row == 13) & newer_k) | (row == 15) | ((row == 16) & newer_i)
    reset = (row == 6) | ((row == 7) & newer_i) | ((row == 10) & ~newer_k)
    reset |= (row == 12) & ~(newer_k & newer_i) & ~(newer_k & bk) & newer_i & older_k
    action[upd] = UPDATE
    action[reset & ~upd] = RESET
    return row, action


def rule(i: int, k: int, yk: float, zk: int, yi: float, zi: int, sk: np.ndarray,
         si: np.ndarray) -> tuple[int, int]:
    """:func:`rules` for one item, in plain Python (faster for the few items a message
    disagrees on): ``(row, action)``."""
    kc = 0 if zk == k else 1 if zk == i else 3 if zk == NOBODY else 2
    ic = 0 if zi == i else 1 if zi == k else 4 if zi == NOBODY else 2 if zi == zk else 3
    row = _ROW_LIST[kc][ic]
    if row in (2, 4, 15):
        return row, UPDATE
    if row == 6:
        return row, RESET
    if row in (5, 8, 14, 17):
        return row, LEAVE
    newer_k = zk != NOBODY and sk[zk] > si[zk]
    newer_i = zi != NOBODY and sk[zi] > si[zi]
    bk = yk > 0.0 if zi == NOBODY else (yk > yi or (yk == yi and zk < zi))
    if row == 1:
        act = UPDATE if bk else LEAVE
    elif row == 3:
        act = UPDATE if newer_i or bk else LEAVE
    elif row in (7, 16):
        act = (RESET if row == 7 else UPDATE) if newer_i else LEAVE
    elif row == 9:
        act = UPDATE if newer_k and bk else LEAVE
    elif row == 10:
        act = UPDATE if newer_k else RESET
    elif row in (11, 13):
        act = UPDATE if newer_k else LEAVE
    else:  # row 12
        older_k = si[zk] > sk[zk]
        reset = RESET if newer_i and older_k else LEAVE
        act = UPDATE if newer_k and (newer_i or bk) else reset
    return row, act


def apply(i: int, k: int, items: np.ndarray, yk: np.ndarray, zk: np.ndarray,
          sk: np.ndarray, y: np.ndarray, z: np.ndarray, s: np.ndarray, now: float
          ) -> Outcome:
    """Receiver ``i`` takes in a message of sender ``k``: for each of ``items`` (k,) the
    sender's ``yk``/``zk`` against its own belief ``y``/``z`` (N,) by :func:`rules`, in
    place; then its timestamps ``s`` (m,) merge with the sender's ``sk`` (``s[k]`` the
    receipt time ``now``, s). An item on which both agree (same winner, same bid) is left
    as it is by every row (row 0 in the outcome): only the others are looked at."""
    items = np.asarray(items, dtype=np.int64)
    yk, zk = np.asarray(yk, dtype=float), np.asarray(zk, dtype=np.int64)
    sk = np.asarray(sk, dtype=float)
    row = np.zeros(len(items), dtype=np.int64)
    action = np.full(len(items), LEAVE, dtype=np.int64)
    at = np.flatnonzero((zk != z[items]) | (yk != y[items]))
    changed = False
    if len(at) <= SCALAR:
        for a in at.tolist():
            it = int(items[a])
            row[a], action[a] = rule(i, k, float(yk[a]), int(zk[a]), float(y[it]), int(z[it]),
                                     sk, s)
            if action[a] == UPDATE:
                y[it], z[it] = yk[a], zk[a]
            elif action[a] == RESET:
                y[it], z[it] = 0.0, NOBODY
            changed |= action[a] != LEAVE
    else:
        its = items[at]
        row[at], action[at] = rules(i, k, yk[at], zk[at], y[its], z[its], sk, s)
        upd, rst = action[at] == UPDATE, action[at] == RESET
        y[its[upd]], z[its[upd]] = yk[at][upd], zk[at][upd]
        y[its[rst]], z[its[rst]] = 0.0, NOBODY
        changed = bool(upd.any() or rst.any())
    mine = s[i]
    np.maximum(s, np.asarray(sk, dtype=float), out=s)
    s[k] = now
    s[i] = mine
    return Outcome(row, action, bool(changed))


def best_bids(items: np.ndarray, bids: np.ndarray, robots: np.ndarray, size: int
              ) -> tuple[np.ndarray, np.ndarray]:
    """The consensus of a complete graph: every robot knows every robot's bids at once, so
    each item's winner is the best bid among the robots that bid for it now (ties to the
    lower robot index). ``items``, ``bids``, ``robots`` (k,) the current bids; returns
    ``(y, z)`` (size,) (no winner: 0, :data:`NOBODY`). With every robot's current bundle
    known to all there is no stale news for Table 1's timestamps to sort out: an item goes
    to its best current bid, and nobody keeps a winner that no longer bids for it."""
    y = np.zeros(size)
    z = np.full(size, NOBODY, dtype=np.int64)
    if len(items):
        items = np.asarray(items, dtype=np.int64)
        order = np.lexsort((np.asarray(robots), -np.asarray(bids, dtype=float), items))
        it = items[order]
        first = np.ones(len(it), dtype=bool)
        first[1:] = it[1:] != it[:-1]
        y[it[first]] = np.asarray(bids, dtype=float)[order][first]
        z[it[first]] = np.asarray(robots, dtype=np.int64)[order][first]
    return y, z
