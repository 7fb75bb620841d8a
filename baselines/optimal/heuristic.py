"""A quick feasible schedule: the solvers' first incumbent and upper bound.

Greedy: repeatedly give the (robot, task) pair whose inspection would end earliest to that
robot (a robot inspects a task at most once; the task must still need inspections). With
dwell 0 each robot's path is then shortened by 2-opt, and visits of the robot that finishes
last are moved to other robots while that lowers the larger of the two finish times.
Deterministic; always feasible (a task that still needs inspections has fewer than
``inspections <= robots`` visitors, so some robot can still take it). Under ``hold="claim"``
the greedy claims a task when both the robot and the task are free (start = claim + travel),
and the result is the better of the greedy's schedule and, with dwell 0, its 2-opt/relocated
paths retimed under the claim rule (:func:`~baselines.optimal.instance.retime`).
"""

from __future__ import annotations

import numpy as np

from .instance import CONFIDENCE_SLACK, Instance, Schedule, evaluate_schedule, retime


def greedy_visits(instance: Instance) -> list[list[tuple[int, float]]]:
    """Per robot its ``(task, start time s)`` visits by the earliest-finish greedy rule (under
    the instance's ``hold`` rule)."""
    cs, legs, dwell = instance.start_time, instance.legs, instance.dwell
    m, n = instance.n_robots, instance.n_tasks
    # what each task still needs and what each visit adds: counts of 1, or confidences
    if instance.gain is None:
        need, gain = instance.inspections.astype(float), np.ones((m, n))
    else:
        assert instance.need is not None
        need, gain = instance.need.astype(float), instance.gain
    need = need.copy()
    done = gain <= 0  # a robot may not inspect a task it has no gain for
    # a sensor type for part of a task: what its carriers still owe
    owed = np.zeros(n) if instance.part is None else instance.part.astype(float).copy()
    carries = np.ones((m, n), dtype=bool) if instance.carries is None else instance.carries
    ready, free = np.zeros(m), np.zeros(n)
    travel = cs.copy()  # (m, n) from each robot's current place
    visits: list[list[tuple[int, float]]] = [[] for _ in range(m)]
    while (need > CONFIDENCE_SLACK).any() or (owed > CONFIDENCE_SLACK).any():
        if instance.hold == "claim":  # claim when robot and task are free, then travel
            start = np.maximum(ready[:, None], free[None, :]) + travel
        else:
            start = np.maximum(ready[:, None] + travel, free[None, :])
        # useless: a task with nothing missing, or a visit without the type to a task whose
        # rest is covered (only its type's part is missing)
        rest = need - np.maximum(owed, 0.0) > CONFIDENCE_SLACK
        useful = (carries & ((need > CONFIDENCE_SLACK) | (owed > CONFIDENCE_SLACK))[None, :]) \
            | (~carries & rest[None, :])
        start[done | ~useful] = np.inf
        i, j = np.unravel_index(int(np.argmin(start)), start.shape)
        visits[i].append((int(j), float(start[i, j])))
        done[i, j] = True
        need[j] -= gain[i, j]
        if carries[i, j]:
            owed[j] -= gain[i, j]
        ready[i] = free[j] = start[i, j] + dwell
        travel[i] = legs[i, j]
    return visits


def path_length(instance: Instance, robot: int, seq: list[int]) -> float:
    """Travel time (s) of robot ``robot`` along ``seq`` from its start (no return)."""
    if not seq:
        return 0.0
    ct = instance.legs[robot]
    legs = sum(float(ct[a, b]) for a, b in zip(seq[:-1], seq[1:]))
    return float(instance.start_time[robot, seq[0]]) + legs


def two_opt(instance: Instance, robot: int, seq: list[int]) -> list[int]:
    """Shorten an open path by segment reversals until none helps."""
    best, best_len = list(seq), path_length(instance, robot, seq)
    improved = True
    while improved:
        improved = False
        for p in range(len(best) - 1):
            for q in range(p + 1, len(best)):
                cand = best[:p] + best[p:q + 1][::-1] + best[q + 1:]
                cand_len = path_length(instance, robot, cand)
                if cand_len < best_len - 1e-9:
                    best, best_len, improved = cand, cand_len, True
    return best


def _best_insertion(instance: Instance, robot: int, seq: list[int],
                    task: int) -> tuple[float, list[int]]:
    options = [seq[:p] + [task] + seq[p:] for p in range(len(seq) + 1)]
    lengths = [path_length(instance, robot, s) for s in options]
    p = int(np.argmin(lengths))
    return lengths[p], options[p]


def relocate(instance: Instance, seqs: list[list[int]], rounds: int = 200) -> list[list[int]]:
    """Move visits off the last-finishing robot while that lowers the pair's larger finish
    time (dwell 0 only: finish time = path length)."""
    seqs = [list(s) for s in seqs]
    for _ in range(rounds):
        lengths = [path_length(instance, i, s) for i, s in enumerate(seqs)]
        worst = int(np.argmax(lengths))
        move = None
        for p, task in enumerate(seqs[worst]):
            rest = seqs[worst][:p] + seqs[worst][p + 1:]
            rest_len = path_length(instance, worst, rest)
            for other in range(instance.n_robots):
                if other == worst or task in seqs[other] or not _may_move(
                        instance, seqs, task, worst, other):
                    continue
                new_len, new_seq = _best_insertion(instance, other, seqs[other], task)
                gain = lengths[worst] - max(rest_len, new_len)
                if gain > 1e-9 and (move is None or gain > move[0]):
                    move = (gain, rest, other, new_seq)
        if move is None:
            break
        _, rest, other, new_seq = move
        seqs[worst], seqs[other] = rest, two_opt(instance, other, new_seq)
    return seqs


def _may_move(instance: Instance, seqs: list[list[int]], task: int, src: int,
              dst: int) -> bool:
    """Whether the visit of ``task`` may move from robot ``src`` to ``dst``: always in the
    thesis's team; with sensor terms only when ``task`` stays complete."""
    if instance.gain is None:
        return True
    visitors = [i for i, s in enumerate(seqs) if task in s and i != src] + [dst]
    return bool(instance.gain[dst, task] > 0) and instance.complete(visitors, task)


def heuristic_schedule(instance: Instance) -> tuple[Schedule, float]:
    """A feasible schedule (under the instance's ``hold`` rule) and its makespan (s)."""
    greedy = greedy_visits(instance)
    if instance.hold == "claim":
        return _claim_schedule(instance, greedy)
    seqs = [[j for j, _ in visits] for visits in greedy]
    keys = None
    if instance.dwell == 0:
        seqs = [two_opt(instance, i, s) for i, s in enumerate(seqs)]
        seqs = relocate(instance, seqs)
    else:  # keep the greedy's order at each task: its start times are the keys
        keys = [[t for _, t in visits] for visits in greedy]
    schedule = retime(instance, seqs, keys)
    return schedule, evaluate_schedule(instance, schedule)


def _claim_schedule(instance: Instance, greedy: list[list[tuple[int, float]]]
                    ) -> tuple[Schedule, float]:
    """The heuristic under ``hold="claim"``: the greedy as it is (its start times order the
    robots at each task) or, with dwell 0, its improved paths retimed; the shorter."""
    seqs = [[j for j, _ in visits] for visits in greedy]
    keys = [[t for _, t in visits] for visits in greedy]
    best = retime(instance, seqs, keys)
    best_makespan = evaluate_schedule(instance, best)
    if instance.dwell == 0:
        short = relocate(instance, [two_opt(instance, i, s) for i, s in enumerate(seqs)])
        other = retime(instance, short)
        other_makespan = evaluate_schedule(instance, other)
        if other_makespan < best_makespan:
            best, best_makespan = other, other_makespan
    return best, best_makespan
