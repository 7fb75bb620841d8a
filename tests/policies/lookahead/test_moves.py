"""The look-ahead annealing's informed moves: the best insertion of one inspection
(``targeted``), ruin and recreate of a few nearby ones (``ruin``), and the options' checks."""

from __future__ import annotations

import random
from collections import Counter

import pytest

import policies
from policies.lookahead import LookaheadAllocator
from policies.lookahead.anneal import anneal, best_insertion, ruin_recreate
from policies.lookahead.plan import PlanState, execute

from .boards import line_state


def _finish(state: PlanState, lists: list[list[int]]) -> list[float]:
    finish = [state.now] * state.m
    execute(state, lists, finish)
    return finish


def test_execute_reports_each_robots_last_inspection_end():
    state = line_state()
    # robot 0: task 0 ends at 1 + 1 = 2 s, then task 1 at 2 + 1 + 1 = 4 s; robot 1: task 2
    # at 1 + 1 = 2 s; robot 2: nothing (finishes now, 0 s)
    assert _finish(state, [[0, 1], [2], []]) == [4.0, 2.0, 0.0]


def test_best_insertion_by_hand():
    state = line_state()
    lists = [[0, 1], [2], []]
    finish = _finish(state, lists)  # [4, 2, 0]
    # task 3 (x = 30) taken from robot 0: robot 1 would end at 2 + 1 + |11 - 30| = 22 s
    # (after its task 2) or 2 + 1 + (|10 - 30| + |30 - 11| - |10 - 11|) = 41 s (before it);
    # robot 2 at 0 + 1 + 10 = 11 s -> robot 2, position 0
    assert best_insertion(state, lists, finish, [0, 1, 2], 0, 3) == (11.0, 2, 0)
    # a robot that has inspected the task (banned) or already plans it is skipped
    state.banned[2] = {3}
    assert best_insertion(state, lists, finish, [0, 1, 2], 0, 3)[1:] == (1, 1)
    lists = [[0, 1, 3], [3, 2], []]
    assert best_insertion(state, lists, finish, [0, 1, 2], 0, 3) is None
    # a = -1: every robot is a candidate, robot 0 included: after its tasks 0 and 1,
    # 4 + 1 + |2 - 11| = 14 s
    state = line_state()
    assert best_insertion(state, [[0, 1], [2], [3]], [4.0, 2.0, 11.0], [0], -1, 2) == \
        (4.0 + 1.0 + 9.0, 0, 2)


def test_ruin_recreate_keeps_every_inspection_on_distinct_robots():
    state = line_state(need=[2, 2, 1, 2])
    lists = [[0, 1, 3], [1, 0], [2, 3]]
    rnd = random.Random(3)
    for size in (1, 2, 3, 5, 7):
        trial = [list(x) for x in lists]
        a = next(r for r, lst in enumerate(trial) if lst)
        assert ruin_recreate(state, trial, _finish(state, trial), [0, 1, 2], a, 0, size, rnd)
        assert Counter(j for lst in trial for j in lst) == Counter({0: 2, 1: 2, 2: 1, 3: 2})
        assert all(len(set(lst)) == len(lst) for lst in trial)
        lists = trial


def test_ruin_recreate_reports_an_inspection_it_cannot_put_back():
    # robot 1 has inspected task 1, so only robot 0 may take it back; once robot 0 may not
    # either, nobody can
    state = line_state(need=[2, 1, 0, 0])
    state.banned = [set(), {1}, {0, 1, 2, 3}]
    lists = [[0, 1], [0], []]
    assert ruin_recreate(state, [list(x) for x in lists], _finish(state, lists), [0, 1],
                          0, 1, 3, random.Random(0))
    state.banned[0] = {1}
    assert not ruin_recreate(state, [list(x) for x in lists], _finish(state, lists),
                              [0, 1], 0, 1, 1, random.Random(0))


@pytest.mark.parametrize("options", [{"targeted": 1.0}, {"ruin": 1.0, "ruin_size": 3},
                                     {"targeted": 0.6, "ruin": 0.2, "ruin_size": 5,
                                      "focus": 0.5}])
def test_informed_annealing_keeps_the_best_plan_and_is_deterministic(options):
    state = line_state(need=[2, 1, 2, 1])
    start = [[0, 1, 2, 3], [0, 2], []]
    first = anneal(state, start, 400, random.Random(5), **options)
    assert first == anneal(state, start, 400, random.Random(5), **options)
    # robot 0 doing everything ends at 34 s; the annealing spreads the work
    assert execute(state, first)[0] < execute(state, start)[0]
    assert Counter(j for lst in first for j in lst) == Counter({0: 2, 1: 1, 2: 2, 3: 1})
    assert all(len(set(lst)) == len(lst) for lst in first)


def test_the_informed_moves_improve_a_bad_plan_where_random_moves_rarely_do():
    # one robot plans every inspection (63 s): 10 steps taking from the critical robot and
    # moving to the best insertion reach the optimum (robot 2 does task 3 in 11 s), while
    # 10 steps of random moves and swaps from the same seed do not (24 s)
    state = line_state()
    start = [[3, 2, 1, 0], [], []]
    informed = anneal(state, start, 10, random.Random(2), focus=1.0, targeted=1.0)
    plain = anneal(state, start, 10, random.Random(2), focus=1.0)
    assert execute(state, informed)[0] == 11.0
    assert execute(state, plain)[0] > 11.0


@pytest.mark.parametrize(("name", "value"), [("targeted", -0.1), ("targeted", 1.5),
                                             ("targeted", float("nan")), ("ruin", 2),
                                             ("ruin", "all"), ("ruin", True)])
def test_bad_shares_are_refused_by_name(name, value):
    with pytest.raises(ValueError, match=name):
        LookaheadAllocator(**{name: value})


@pytest.mark.parametrize("value", [0, -2, 1.5, "3"])
def test_bad_ruin_size_is_refused_by_name(value):
    with pytest.raises(ValueError, match="ruin_size"):
        LookaheadAllocator(ruin_size=value)


def test_move_options_by_name():
    allocator = policies.make_allocator("lookahead[targeted=0.3,ruin=0.1,ruin_size=4]")
    assert isinstance(allocator, LookaheadAllocator)
    assert (allocator.targeted, allocator.ruin, allocator.ruin_size) == (0.3, 0.1, 4)
    assert "targeted=0.3" in repr(allocator) and "ruin_size=4" in repr(allocator)
