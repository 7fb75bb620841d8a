"""The chapter 3 rules on the task board."""

import numpy as np
import pytest

from mrta_env.config import TaskSpec
from mrta_env.sim.tasks import AllocationRuleError, TaskBoard


def _board():
    b = TaskBoard(capacity=3, num_robots=3)
    b.add(0, TaskSpec(0.0, 0.0, 2), 0.0)
    b.add(1, TaskSpec(1.0, 1.0, 1), 0.0)
    return b


def test_claimable_mask():
    b = _board()
    free = np.array([True, True, False])
    c = b.claimable(free)
    assert c.tolist() == [[True, True, False], [True, True, False], [False, False, False]]
    b.assign(0, 0)
    assert not b.claimable(free)[1, 0]  # held by robot 0


def test_one_robot_at_a_time():
    b = _board()
    b.assign(0, 0)
    with pytest.raises(AllocationRuleError, match="robot 0 holds it"):
        b.assign(1, 0)


def test_distinct_robots_per_task_and_completion():
    b = _board()
    b.assign(0, 0)
    assert not b.record_inspection(0, 0, 5.0)
    with pytest.raises(AllocationRuleError, match="already inspected"):
        b.assign(0, 0)
    b.assign(1, 0)
    assert b.record_inspection(1, 0, 9.0)
    assert b.complete[0] and b.completion_time[0] == 9.0
    assert not b.active[0]
    with pytest.raises(AllocationRuleError, match="not on the board"):
        b.assign(2, 0)


def test_not_arrived_not_claimable():
    b = _board()
    with pytest.raises(AllocationRuleError, match="not on the board"):
        b.assign(0, 2)
    assert not b.claimable(np.ones(3, bool))[:, 2].any()


def test_inspection_needs_the_task():
    b = _board()
    with pytest.raises(AllocationRuleError, match="without holding it"):
        b.record_inspection(0, 1, 1.0)
