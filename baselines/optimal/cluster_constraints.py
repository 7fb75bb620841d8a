"""The constraints of the CP-SAT model of the relaxation ``R(S)`` (see
:mod:`baselines.optimal.cluster`, whose docstring states and proves them): each robot's
visits of ``S`` and the ways into them, the pooled robots' order, and what binds the team
(visit counts, disjoint holds and shadows, the ranks). Times are integers in units of
``1 / scale`` s, each offset rounded down as one number.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .instance import Instance

__all__ = ["floor_units", "order_by_first_claim", "robot_entries", "robot_visits",
           "team_constraints"]


def floor_units(x: float, scale: float) -> int:
    """``x`` s in integer units of ``1 / scale`` s, rounded down."""
    return int(math.floor(x * scale))


def robot_visits(m, instance: Instance, i: int, S: list[int], cs: np.ndarray, T, hi: int,
                  scale: float, held: dict[int, list], count: dict[int, list]
                  ) -> tuple[Any, list, dict, dict]:
    """Robot ``i``'s possible visits of the tasks of ``S``: a visit literal, a start and a
    claim (integer units of ``1 / scale`` s) and the hold interval per task (appended to
    ``held`` and ``count``); returns ``(used, arcs, start, claim)``, ``arcs`` the circuit's
    arcs so far (the start node's self-loop and each task's skip and return arcs)."""
    D = instance.dwell
    used = m.NewBoolVar(f"u{i}")
    arcs = [(0, 0, used.Not())]
    start, claim, visit = {}, {}, {}
    for q, j in enumerate(S):
        visit[j] = m.NewBoolVar(f"y{i}_{j}")
        start[j] = m.NewIntVar(min(floor_units(cs[i, j], scale), hi), hi, f"s{i}_{j}")
        claim[j] = m.NewIntVar(0, hi, f"c{i}_{j}")
        arcs += [(q + 1, q + 1, visit[j].Not()), (q + 1, 0, m.NewBoolVar(f"e{i}_{j}"))]
        m.AddImplication(visit[j], used)
        m.Add(start[j] + floor_units(D, scale) <= T).OnlyEnforceIf(visit[j])
        size = m.NewIntVar(0, hi, f"h{i}_{j}")
        m.Add(size == start[j] + floor_units(D, scale) - claim[j])
        held[j].append(m.NewOptionalIntervalVar(claim[j], size,
                                                start[j] + floor_units(D, scale), visit[j],
                                                f"hold{i}_{j}"))
        count[j].append(visit[j])
    return used, arcs, start, claim


def robot_entries(m, instance: Instance, i: int, S: list[int], out: list[int],
                   cs: np.ndarray, arcs: list, start: dict, claim: dict,
                   by_y: dict[int, list], into: dict, shade: dict[int, list] | None, hi: int,
                   scale: float) -> list:
    """The arcs into each task j of ``S`` for robot ``i`` (appended to ``arcs``), each with
    its ways in (see the module docstring: from the start or from a previous task p of S,
    directly or through an outside task y last); returns the arcs from the start node."""
    ct, D = instance.task_time, instance.dwell
    firsts = []
    for q, j in enumerate(S):
        # entering j from the start, directly or through outside task y last
        ways = [(None, floor_units(cs[i, j], scale), 0, floor_units(cs[i, j], scale), None)]
        ways += [(y, floor_units(cs[i, y] + D + ct[y, j], scale),
                  floor_units(cs[i, y] + D, scale), floor_units(ct[y, j], scale),
                  (0, floor_units(cs[i, y] + D, scale),
                   floor_units(min([cs[i, y]] + [ct[z, y] for z in out if z != y]) + D, scale)))
                 for y in out]
        arc = m.NewBoolVar(f"f{i}_{j}")
        firsts.append(arc)
        arcs.append((0, q + 1, arc))
        _ways(m, arc, ways, None, start[j], claim[j], by_y, into, j, f"{i}_{j}", shade, hi)
        for r, p in enumerate(S):
            if p == j:
                continue
            ways = [(None, floor_units(D + ct[p, j], scale), floor_units(D, scale),
                     floor_units(ct[p, j], scale), None)]
            ways += [(y, floor_units(2 * D + ct[p, y] + ct[y, j], scale),
                      floor_units(2 * D + ct[p, y], scale), floor_units(ct[y, j], scale),
                      (floor_units(D, scale), floor_units(2 * D + ct[p, y], scale),
                       floor_units(min([ct[p, y]] + [ct[z, y] for z in out if z != y]) + D,
                              scale)))
                     for y in out]
            arc = m.NewBoolVar(f"x{i}_{p}_{j}")
            arcs.append((r + 1, q + 1, arc))
            _ways(m, arc, ways, start[p], start[j], claim[j], by_y, into, j,
                  f"{i}_{p}_{j}", shade, hi)
    return firsts


def order_by_first_claim(m, i: int, used, claim: dict, S: list[int], firsts: list,
                          firsts_claim: list, hi: int) -> None:
    """Pooled (identical) robots: robot ``i``'s first claim (``hi`` when unused) is no
    earlier than the previous robot's (``firsts_claim``, to which it is appended)."""
    first = m.NewIntVar(0, hi, f"first{i}")
    m.Add(first == hi).OnlyEnforceIf(used.Not())
    for q, j in enumerate(S):
        m.Add(first == claim[j]).OnlyEnforceIf(firsts[q])
    if firsts_claim:
        m.Add(firsts_claim[-1] <= first)
    firsts_claim.append(first)


def team_constraints(m, instance: Instance, S: list[int], out: list[int],
                      held: dict[int, list], count: dict[int, list], from_y: dict[int, list],
                      into: dict, shade: dict[int, list] | None, ranks: bool,
                      scale: float) -> None:
    """What binds the robots together: ``k_j`` visits and disjoint holds per task of ``S``,
    at most ``k_y`` entries through outside task y, disjoint shadows at y and the ranks."""
    k = instance.inspections
    for j in S:
        m.Add(sum(count[j]) == int(k[j]))
        m.AddNoOverlap(held[j])
    for y in out:
        if from_y[y]:
            m.Add(sum(from_y[y]) <= int(k[y]))  # only k_y robots ever stand at y
    for held_y in (shade or {}).values():
        m.AddNoOverlap(held_y)
    if ranks:
        for (y, j), entries in into.items():
            _ranks(m, instance, y, (j,), entries, scale)
        if len(S) > 1:
            for y in out:
                _ranks(m, instance, y, tuple(S), [e for j in S for e in into[y, j]], scale)


def _ranks(m, instance: Instance, y: int, into: tuple[int, ...], entries: list,
           scale: float) -> None:
    """The t-th entry into a task of ``into`` through y (in y's order) claims it no sooner
    than ``A_y + D + (t - 1) (e + D)`` (s), e the least ``e_yj`` over j in ``into``: see the
    module docstring."""
    cs, ct, D = instance.start_time, instance.task_time, instance.dwell
    a_y = float(cs[:, y].min())
    e = min(min([a_y] + [float(ct[z, y]) for z in range(instance.n_tasks) if z not in (y, j)])
            for j in into)
    for t in range(2, min(int(instance.inspections[y]), len(entries)) + 1):
        g = floor_units(a_y + D + (t - 1) * (e + D), scale)
        early = []
        for q, (lit, claim) in enumerate(entries):
            b = m.NewBoolVar(f"early{y}_{into}_{t}_{q}")
            m.Add(claim >= g).OnlyEnforceIf(lit, b.Not())
            early.append(b)
        m.Add(sum(early) <= t - 1)


def _ways(m, arc, ways: list[tuple], before, start, claim, by_y: dict[int, list],
          into: dict, j: int, name: str, shade: dict[int, list] | None, hi: int) -> None:
    """Exactly one way per arc used: ``(outside task y or None, start offset, claim offset,
    least travel, shadow)`` in integer units, offsets from ``before`` (the previous S
    visit's start) or from 0 when it is None; the entries through y are recorded for
    :func:`_ranks`. ``shadow``: ``(claim offset, end offset, least size)`` of the hold at y
    of an entry through y, added to ``shade[y]`` (the shadow holds) when it is not None."""
    lits = []
    for y, s_off, c_off, hold, shadow in ways:
        lit = m.NewBoolVar(f"w{name}_{y}")
        lits.append(lit)
        base = 0 if before is None else before
        m.Add(start >= base + s_off).OnlyEnforceIf(lit)
        m.Add(claim >= base + c_off).OnlyEnforceIf(lit)
        m.Add(start - claim >= hold).OnlyEnforceIf(lit)
        if y is None:
            continue
        by_y[y].append(lit)
        into[y, j].append((lit, claim))
        if shade is not None:
            y_claim = m.NewIntVar(0, hi, f"yc{name}_{y}")
            y_end = m.NewIntVar(0, hi, f"ye{name}_{y}")
            size = m.NewIntVar(0, hi, f"yh{name}_{y}")
            m.Add(size == y_end - y_claim)
            m.Add(y_claim >= base + shadow[0]).OnlyEnforceIf(lit)
            m.Add(y_end >= base + shadow[1]).OnlyEnforceIf(lit)
            m.Add(size >= shadow[2]).OnlyEnforceIf(lit)
            m.Add(y_end <= claim).OnlyEnforceIf(lit)
            shade[y].append(m.NewOptionalIntervalVar(y_claim, size, y_end, lit,
                                                     f"yhold{name}_{y}"))
    m.Add(sum(lits) == arc)
