"""Per-episode measurements on hand-made episodes: legs, endgame, tour excess."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from baselines.measures import (
    EXACT_MAX,
    best_path,
    endgame_start,
    episode_measures,
    held_karp_path,
    leg_lengths,
    local_search_path,
    path_length,
)


def metrics(robots, tasks):
    """A minimal ``env.metrics()``: robots as (start, [(task, time), ...]), tasks as
    (x, y, completion time)."""
    return {"robots": [{"start": [*start, 0.0], "visits": [list(v) for v in visits]}
                       for start, visits in robots],
            "tasks": [{"task": j, "x": x, "y": y, "completion_time": c}
                      for j, (x, y, c) in enumerate(tasks)]}


# Tasks on a line: t0 (3, 0), t1 (1, 0), t2 (2, 0), t3 (10, 0), t4 (0, 4), completed at
# 30, 10, 20, 50, 40 s. Robot 0 starts at the origin and inspects t0, t1, t2 (at 5, 10,
# 20 s): legs 3, 2, 1 m, 6 m in all; the best order t1, t2, t0 is 1 + 1 + 1 = 3 m: excess
# 6 / 3 - 1 = 1.0, 3 m extra. Robot 1 starts at (10, 3) and inspects t3 then t4 (at 12 and
# 40 s): legs 3 m and hypot(10, 4) = 10.770 m; the other order is hypot(10, 1) + 10.770 =
# 20.82 m, so its order is the best: excess 0. Robot 2 inspected nothing.
# Endgame: 5 tasks, so it starts when the second completes (t2 at 20 s) and lasts to the
# last completion (t3 at 50 s): 30 s. Legs ending at or after 20 s: robot 0's third (1 m,
# at 20 s) and robot 1's second (10.770 m, at 40 s). Last legs: 1 m and 10.770 m.
TASKS = [(3.0, 0.0, 30.0), (1.0, 0.0, 10.0), (2.0, 0.0, 20.0), (10.0, 0.0, 50.0),
         (0.0, 4.0, 40.0)]
ROBOTS = [((0.0, 0.0), [(0, 5.0), (1, 10.0), (2, 20.0)]),
          ((10.0, 3.0), [(3, 12.0), (4, 40.0)]),
          ((-5.0, -5.0), [])]
DIAG = math.hypot(10.0, 4.0)


def test_hand_made_episode():
    m = episode_measures(metrics(ROBOTS, TASKS))
    assert m["endgame_time"] == pytest.approx(30.0)
    assert m["last_leg"] == pytest.approx((1.0 + DIAG) / 2)
    assert m["endgame_leg"] == pytest.approx((1.0 + DIAG) / 2)
    assert m["tour_excess"] == pytest.approx((1.0 + 0.0) / 2)  # over robots with 2+ tasks
    assert m["tour_extra"] == pytest.approx((3.0 + 0.0 + 0.0) / 3)  # m, over all robots
    assert m["tour_heuristic"] == 0


def test_incomplete_episode_has_no_endgame():
    tasks = [*TASKS[:4], (0.0, 4.0, None)]
    m = episode_measures(metrics(ROBOTS, tasks))
    assert math.isnan(m["endgame_time"]) and math.isnan(m["endgame_leg"])
    assert m["last_leg"] == pytest.approx((1.0 + DIAG) / 2)


def test_endgame_start():
    assert endgame_start([5.0, 1.0, 3.0, 4.0, 2.0]) == 2.0  # 3 left after the 2nd
    assert endgame_start([7.0, 8.0, 9.0]) == 0.0  # 3 tasks: all of it is endgame
    assert endgame_start([]) == 0.0


def test_legs_and_paths():
    pts = np.array([[3.0, 0.0], [3.0, 4.0]])
    np.testing.assert_allclose(leg_lengths([0.0, 0.0], pts), [3.0, 4.0])
    assert path_length([0.0, 0.0], pts, [1, 0]) == pytest.approx(5.0 + 4.0)
    assert held_karp_path([0.0, 0.0], np.zeros((0, 2))) == 0.0


@pytest.mark.parametrize("seed", range(8))
def test_exact_order_equals_enumeration_and_the_search_never_beats_it(seed):
    rng = np.random.default_rng(seed)
    k = 2 + seed % 6
    start, pts = rng.uniform(-9, 9, 2), rng.uniform(-9, 9, (k, 2))
    brute = min(path_length(start, pts, o) for o in itertools.permutations(range(k)))
    assert held_karp_path(start, pts) == pytest.approx(brute, abs=1e-9)
    assert local_search_path(start, pts) >= brute - 1e-9


def test_above_the_exact_size_the_bound_is_between_best_and_actual():
    rng = np.random.default_rng(3)
    start, pts = rng.uniform(-9, 9, 2), rng.uniform(-9, 9, (EXACT_MAX + 3, 2))
    length, exact = best_path(start, pts)
    assert not exact and length <= path_length(start, pts) + 1e-9
    # the same points on a line, visited out of order: the search finds the sorted order
    line = np.column_stack([rng.permutation(EXACT_MAX + 3) + 1.0, np.zeros(EXACT_MAX + 3)])
    length, exact = best_path([0.0, 0.0], line)
    assert not exact and length == pytest.approx(EXACT_MAX + 3)
    m = episode_measures(metrics([((0.0, 0.0), [(j, float(j)) for j in range(len(line))])],
                                 [(x, y, 1.0) for x, y in line]))
    assert m["tour_heuristic"] == 1 and m["tour_excess"] > 0
