"""The chapter 3 rules on the task board."""

import copy
import pickle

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


def test_kept_counts_follow_the_board():
    """``active``, ``open_tasks``, ``n_active`` and ``todo`` (kept with each change) equal
    their definitions from the arrays after every arrival, claim, release and inspection of
    a random run, held or not; ``active`` and ``open_tasks`` are read-only."""
    rng = np.random.default_rng(3)
    for held in (True, False):
        b = TaskBoard(capacity=6, num_robots=4)
        waiting = list(range(6))
        for _ in range(60):
            if waiting and rng.random() < 0.3:
                task = waiting.pop(0)
                b.add(task, TaskSpec(0.0, 0.0, int(rng.integers(1, 5))), 0.0)
            else:
                options = np.argwhere(b.claimable(np.ones(4, bool)))
                if len(options):
                    robot, task = (int(k) for k in options[rng.integers(len(options))])
                    if held:
                        b.assign(robot, task)
                    if held and rng.random() < 0.2:  # its holder fails: released, to do
                        b.release(task)
                    else:
                        b.record_inspection(robot, task, 1.0, held=held)
            active = b.arrived & ~b.complete
            assert b.active.tolist() == active.tolist()
            assert b.open_tasks.tolist() == (active & (b.assigned == -1)).tolist()
            assert b.n_active == int(active.sum())
            assert b.todo.tolist() == (active[None, :] & ~b.inspected).sum(axis=1).tolist()
            assert b.can_contribute(np.array([2, 0])).tolist() == [b.todo[2] > 0,
                                                                   b.todo[0] > 0]
        assert b.complete.any()
        for view in (b.active, b.open_tasks):
            with pytest.raises(ValueError, match="read-only"):
                view[0] = True


def test_a_copied_or_unpickled_board_keeps_its_views_in_step():
    """``active`` and ``open_tasks`` are views of masks kept with every change; a deep copy
    or a pickle round trip (a planner branching an episode) must not cut them loose."""
    b = _board()
    for other in (copy.deepcopy(b), pickle.loads(pickle.dumps(b))):
        other.add(2, TaskSpec(2.0, 2.0, 1), 1.0)
        other.assign(0, 0)
        assert other.active.tolist() == [True, True, True]
        assert other.open_tasks.tolist() == [False, True, True]
        assert b.active.tolist() == [True, True, False]  # the original is its own
        assert b.open_tasks.tolist() == [True, True, False]
        with pytest.raises(ValueError, match="read-only"):
            other.active[0] = False
