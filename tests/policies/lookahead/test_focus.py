"""The look-ahead annealing's focus on the critical robot: which robot a plan's makespan
waits for, how a step picks the robot it takes an inspection from, and the option's checks."""

from __future__ import annotations

import random

import pytest

import policies
from policies.lookahead import LookaheadAllocator
from policies.lookahead.anneal import anneal, pick_source
from policies.lookahead.plan import execute

from .boards import line_state


def test_the_critical_robot_is_the_one_whose_inspection_ends_last():
    state = line_state()
    # robot 0: tasks 0, 1 (ends 2 + 1 + 1 + 1 = 4 s); robot 1: task 2 (2 s); robot 2: task
    # 3 (11 s) -> robot 2 sets the makespan
    makespan, total, critical = execute(state, [[0, 1], [2], [3]])
    assert (makespan, critical) == (11.0, 2)
    # robot 0 takes every task: it is critical
    assert execute(state, [[0, 1, 2, 3], [], []])[2] == 0
    # nothing planned: no critical robot, the makespan is now
    assert execute(state, [[], [], []]) == (0.0, 0.0, -1)


def test_focus_picks_the_critical_robot_and_zero_draws_as_before():
    robots = [0, 2, 5, 7]
    # focus 1: always the critical robot; focus 0: one uniform draw, the same as
    # robots[rnd.randrange(len(robots))] on a generator in the same state
    rnd = random.Random(4)
    assert {pick_source(robots, 5, 1.0, rnd) for _ in range(50)} == {5}
    a, b = random.Random(9), random.Random(9)
    assert [pick_source(robots, 5, 0.0, a) for _ in range(200)] == \
        [robots[b.randrange(len(robots))] for _ in range(200)]
    assert a.random() == b.random()  # and no extra draws
    # no critical robot yet: uniform whatever the focus
    picks = {pick_source(robots, -1, 1.0, rnd) for _ in range(200)}
    assert picks == set(robots)
    # focus 0.5: the critical robot about half the time plus its uniform share
    share = sum(pick_source(robots, 2, 0.5, rnd) == 2 for _ in range(4000)) / 4000
    assert 0.5 + 0.5 / 4 - 0.04 < share < 0.5 + 0.5 / 4 + 0.04


def test_focus_keeps_the_best_plan_and_is_deterministic():
    state = line_state()
    start = [[0, 1, 2, 3], [], []]
    first = anneal(state, start, 300, random.Random(1), focus=0.5)
    again = anneal(state, start, 300, random.Random(1), focus=0.5)
    assert first == again
    assert execute(state, first)[0] <= execute(state, start)[0]
    assert sorted(j for lst in first for j in lst) == [0, 1, 2, 3]


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), "half", True])
def test_bad_focus_is_refused_by_name(value):
    with pytest.raises(ValueError, match="focus"):
        LookaheadAllocator(focus=value)


def test_focus_variant_by_name():
    allocator = policies.make_allocator("lookahead[focus=0.5]")
    assert isinstance(allocator, LookaheadAllocator) and allocator.focus == 0.5
