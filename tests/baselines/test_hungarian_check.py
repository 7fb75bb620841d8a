"""The offline Hungarian schedule against exhaustive enumeration on tiny worlds."""

from __future__ import annotations

import pytest

from baselines.hungarian_check import best_makespan, compare, execute, tiny_world
from policies.hungarian import plan_schedule


def test_crossing_world_by_hand():
    """R0 (0, 0), R1 (4, 0); T0 (0, 1), T1 (4, 1), two inspections each: each robot goes up
    1 m to its own task, then crosses 4 m to the other: 5 s at 1 m/s, the best there is."""
    robots, tasks = [[0, 0], [4, 0]], [[0, 1], [4, 1]]
    assert execute([[0, 1], [1, 0]], robots, tasks) == pytest.approx(5.0)
    # both robots to T0 first: R1 waits for R0 to arrive (1 s), drives hypot(4, 1)
    assert execute([[0, 1], [0, 1]], robots, tasks) == pytest.approx(1 + 17 ** 0.5 + 4)
    assert best_makespan(robots, tasks, [2, 2]) == pytest.approx(5.0)


def test_the_schedule_is_never_better_than_the_best():
    for seed in range(1, 6):
        robot_xy, task_xy, required = tiny_world(seed)
        plan = plan_schedule(robot_xy, task_xy, required, speed=1.0).makespan
        assert plan >= best_makespan(robot_xy, task_xy, required) - 1e-9


def test_the_hungarian_schedule_is_optimal_on_only_7_of_30_tiny_worlds():
    """The figure the report cites: seeds 1-30 (other samples give other counts: seeds 0-29
    give 8, seeds 30-59 give 3; 54 of seeds 1-300)."""
    check = compare(30, 1)
    assert (check.worlds, check.optimal) == (30, 7)
    assert 1.0 < check.mean_ratio < check.max_ratio
    assert "only 7 of 30 tiny worlds" in check.sentence()
