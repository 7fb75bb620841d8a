"""Look-ahead at scale: plan repair after each kind of board change, the counted work
budget, small budgets, windows, the numpy uncrossing, the distance cache, and whole
episodes with more robots than the thesis's (valid claims, deterministic)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

import policies
from policies.common.snapshot import snapshot
from policies.lookahead import LookaheadAllocator
from policies.lookahead.allocator import UNCROSS_NUMPY, uncrossed
from policies.lookahead.anneal import Work, anneal, plan_units
from policies.lookahead.build import greedy_plan, hungarian_plan
from policies.lookahead.plan import Distances, PlanState, execute, plan_state
from policies.lookahead.repair import is_valid, repair_plan

from .boards import checked_episode, random_state, random_tasks


def _state(seed=0, m=12, n=10):
    state = random_state(np.random.default_rng(seed), m=m, n=n)
    return state, hungarian_plan(state)


def _copy(state: PlanState, **changes) -> PlanState:
    fields = dict(now=state.now, speed=state.speed, dwell=state.dwell, dist=state.dist,
                  place=state.place[:], ready=state.ready[:], holding=state.holding[:],
                  need=state.need[:], banned=[set(b) for b in state.banned],
                  task_xy=state.task_xy, robot_xy=state.robot_xy)
    fields.update(changes)
    return PlanState(**fields)


def test_a_plan_that_still_covers_the_board_is_kept():
    state, lists = _state()
    assert is_valid(state, lists)
    kept, dropped, inserted = repair_plan(state, lists)
    assert (kept, dropped, inserted) == (lists, 0, 0)
    assert kept is not lists


@pytest.mark.parametrize("seed", range(5))
def test_repair_after_each_kind_of_board_change(seed):
    state, lists = _state(seed)
    robots = state.in_play()
    planned = [(r, j) for r in robots for j in lists[r]]
    # a new task (a slot that needed nothing now needs inspections): inserted, the rest kept
    j = next(k for k in range(state.n) if state.need[k] == 0 or k == state.n - 1)
    able = sum(1 for r in robots if j not in state.banned[r] and j not in lists[r])
    need = state.need[:]
    need[j] += min(2, able)
    new, dropped, inserted = repair_plan(_copy(state, need=need), lists)
    assert is_valid(_copy(state, need=need), new)
    assert (dropped, inserted) == (0, min(2, able))
    # a completed inspection (another robot than planned did it): the surplus is trimmed
    # (a task left with nothing to plan is simply done: dropped, not counted)
    r, j = [(q, k) for q, k in planned if state.need[k] >= 2][seed]
    need = state.need[:]
    need[j] -= 1
    new, dropped, inserted = repair_plan(_copy(state, need=need), lists)
    assert is_valid(_copy(state, need=need), new) and (dropped, inserted) == (1, 0)
    need[j] = 0
    new, dropped, inserted = repair_plan(_copy(state, need=need), lists)
    assert is_valid(_copy(state, need=need), new) and (dropped, inserted) == (0, 0)
    # a refused claim (the claimer's entry was dropped but the task still needs it)
    short = [list(x) for x in lists]
    short[r].remove(j)
    new, dropped, inserted = repair_plan(state, short)
    assert is_valid(state, new) and (dropped, inserted) == (0, 1)
    # a lost robot: its list goes to the others
    lost = max(robots, key=lambda q: len(lists[q]))
    ready, banned = state.ready[:], [set(b) for b in state.banned]
    ready[lost], banned[lost] = math.inf, set(range(state.n))
    gone = _copy(state, ready=ready, banned=banned)
    gone.need = [min(k, sum(1 for q in gone.in_play() if t not in gone.banned[q]))
                 for t, k in enumerate(gone.need)]
    new, dropped, inserted = repair_plan(gone, lists)
    assert is_valid(gone, new) and new[lost] == []
    # a task done by a robot that had planned it and may no longer plan it (banned)
    banned = [set(b) for b in state.banned]
    banned[r].add(j)
    need = state.need[:]
    need[j] -= 1
    new, _, _ = repair_plan(_copy(state, banned=banned, need=need), lists)
    assert is_valid(_copy(state, banned=banned, need=need), new) and j not in new[r]


def test_repair_of_no_plan_builds_one_by_insertion():
    state, _ = _state(4)
    new, dropped, inserted = repair_plan(state, None)
    assert is_valid(state, new) and dropped == 0 and inserted == state.planned()


@pytest.mark.parametrize("window", [0, 4])
def test_the_work_budget_caps_the_work(window):
    """The annealing stops at its step budget or once its counted work reaches the cap
    (one evaluation past it at most), and the count is the same on every run."""
    state, lists = _state(2, m=30, n=25)
    unit = plan_units(state, lists)
    for cap in (1, 10 * unit, 60 * unit):
        work = Work()
        out = anneal(state, lists, 10_000, random.Random(0), 0.5, 0.6, 0.2, 5, window,
                     cap, work)
        assert work.units <= max(cap, unit) + unit
        assert work.steps < 10_000 and is_valid(state, out)
        again = Work()
        assert anneal(state, lists, 10_000, random.Random(0), 0.5, 0.6, 0.2, 5, window,
                      cap, again) == out
        assert again == work
    work = Work()
    anneal(state, lists, 200, random.Random(0), 0.5, 0.6, 0.2, 5, window, None, work)
    assert work.steps == 200 and work.evaluations <= 201 + work.windows
    assert (work.windows > 0) == (window > 0)


@pytest.mark.parametrize("window", [0, 4])
def test_the_annealing_never_returns_a_worse_plan(window):
    state, lists = _state(5, m=30, n=25)
    start = execute(state, lists)
    for seed in range(3):
        out = anneal(state, lists, 300, random.Random(seed), 0.5, 0.6, 0.2, 5, window)
        end = execute(state, out)
        robots = len(state.in_play())
        assert end[0] + 0.02 * end[1] / robots <= start[0] + 0.02 * start[1] / robots + 1e-9
        assert is_valid(state, out)


def test_uncrossing_in_numpy_is_the_pairwise_loop():
    rng = np.random.default_rng(0)
    for _ in range(30):
        k = int(rng.integers(UNCROSS_NUMPY, 60))
        robots = rng.uniform(-10, 10, (k, 2))
        tasks = rng.uniform(-10, 10, (k, 2))
        eligible = rng.random((k, k)) < 0.8
        claims = [(r, j) for r, j in enumerate(rng.permutation(k).tolist())
                  if eligible[r, j]]
        got = uncrossed(claims, robots, tasks, eligible)
        small = [list(claims[i:i + UNCROSS_NUMPY - 1])
                 for i in range(0, len(claims), UNCROSS_NUMPY - 1)]
        assert sorted(j for _, j in got) == sorted(j for _, j in claims)
        assert [r for r, _ in got] == [r for r, _ in claims]
        for part in small:  # below the threshold: the pairwise loop itself
            assert uncrossed(part, robots, tasks, eligible) == \
                _pairwise(part, robots, tasks, eligible)
        assert got == _pairwise(claims, robots, tasks, eligible)


def _pairwise(claims, robots, tasks, eligible):
    """The pairwise loop of :func:`uncrossed`, written out (the reference)."""
    from policies.lookahead.allocator import crosses
    claims = list(claims)
    for _ in range(len(claims) ** 2 + 1):
        swapped = False
        for x in range(len(claims)):
            for y in range(x + 1, len(claims)):
                (ra, ja), (rb, jb) = claims[x], claims[y]
                if (eligible[ra, jb] and eligible[rb, ja]
                        and crosses(robots[ra], tasks[ja], robots[rb], tasks[jb])):
                    claims[x], claims[y] = (ra, jb), (rb, ja)
                    swapped = True
        if not swapped:
            break
    return claims


def test_the_distance_cache_gives_fresh_distances():
    rng = np.random.default_rng(0)
    cache = Distances()
    xy = rng.uniform(-10, 10, (40, 2))
    for step in range(6):
        if step == 2:
            xy = xy.copy()
            xy[[3, 7]] = rng.uniform(-10, 10, (2, 2))  # two arrivals
        if step == 4:
            xy = rng.uniform(-10, 10, (45, 2))  # more slots
        fresh = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        assert cache.tasks(xy) == fresh.tolist()
        assert np.array_equal(cache.array(), fresh)
        robot = rng.uniform(-10, 10, 2)
        assert cache.robot(1, robot) == np.hypot(robot[0] - xy[:, 0],
                                                 robot[1] - xy[:, 1]).tolist()


def _episode(name, robots=30, tasks=24, arena=20.0, seed=1):
    """A kinematic episode on a random world, checking every decision against the masks
    and every plan's validity; returns the metrics, decisions and the allocator."""
    allocator = policies.make_allocator(name)
    env = policies.make_env(allocator, num_robots=robots, motion="kinematic",
                            tasks=random_tasks(tasks, arena, seed),
                            arena={"width": arena, "height": arena})
    metrics, decisions = checked_episode(env, allocator, seed)
    return metrics, decisions, allocator


# rollout_limit=0: the construction and repair of large boards on this small one
LARGE = "rollout_limit=0"


@pytest.mark.parametrize("name", [
    f"lookahead[iterations=60,plan_iterations=120,{LARGE}]",
    f"lookahead[iterations=0,plan_iterations=0,{LARGE}]",  # the construction alone
    f"lookahead[iterations=5,work=1,start=greedy,{LARGE}]",  # one evaluation's budget
    "lookahead[iterations=40,window=0,start=hungarian,replan=repair]",
])
def test_scale_episodes_are_valid_and_complete(name):
    metrics, decisions, allocator = _episode(name)
    assert metrics["all_tasks_complete"]
    assert allocator.plans == 1  # built once, then kept and repaired
    assert {m.kind.name for d in decisions for m in d.messages} == {"ACCEPT", "PERFORMED"}


def test_a_small_board_is_rebuilt_by_rollout_when_the_plan_breaks():
    """With the defaults this 30 x 24 board is small enough for the rollout: a board
    change (here the claims the uncrossing swapped) builds a new plan, as before."""
    metrics, _, allocator = _episode("lookahead[iterations=30,plan_iterations=60]")
    assert metrics["all_tasks_complete"]
    assert set(allocator.built) == {"rollout"} and allocator.repairs == 0


def test_scale_episodes_are_deterministic_and_count_their_work():
    name = f"lookahead[iterations=60,plan_iterations=120,{LARGE}]"
    a, b = _episode(name), _episode(name)
    assert a[0] == b[0] and a[1] == b[1]
    assert a[2].work_total == b[2].work_total and a[2].work_total.windows > 0
    assert a[2].work_total.units > 0


def test_a_small_budget_still_beats_neither_baseline_by_less_than_its_construction():
    """The construction alone is the better of the greedy and online Hungarian plans, so
    its episode ends no later than the better of those two allocators' (kinematic: the
    planning model is the env; uncross off, so the claims are the plan's)."""
    base = {}
    for name in ("greedy", "hungarian_online"):
        base[name] = _episode(name)[0]["completion_time"]
    got = _episode(f"lookahead[iterations=0,plan_iterations=0,uncross=false,{LARGE}]")[0]
    assert got["completion_time"] <= min(base.values()) + 1e-6


def test_plan_state_reads_the_same_with_a_cache(kit):
    obs, infos, team = kit.board_point([[0, 0], [0, 4], [3, 3]], [[0, 2], [3, 0], [1, 1]],
                                       remaining=[2, 1, 1])
    snap = snapshot(team.agents, obs, infos)
    cache = Distances()
    first = plan_state(snap, 1.0, 0.0, cache)
    again = plan_state(snap, 1.0, 0.0, cache)
    fresh = plan_state(snap, 1.0, 0.0)
    assert first.dist == again.dist == fresh.dist
    assert fresh.need == [2, 1, 1] and fresh.in_play() == [0, 1, 2]
    assert is_valid(fresh, greedy_plan(fresh))


def test_new_options_are_checked_by_name():
    for bad, match in [("lookahead[window=-1]", "window"), ("lookahead[work=-3]", "work"),
                       ("lookahead[replan=never]", "replan"),
                       ("lookahead[start=best]", "start"),
                       ("lookahead[rollout_limit=1.5]", "rollout_limit"),
                       ("lookahead[budget_team=-2]", "budget_team")]:
        with pytest.raises(ValueError, match=match):
            policies.make_allocator(bad)
    a = policies.make_allocator("lookahead[window=0,work=0,replan=rebuild,start=rollout]")
    assert isinstance(a, LookaheadAllocator) and a.window == 0 and a.work == 0
    assert "replan='rebuild'" in repr(a)


def test_replan_always_keeps_no_plan_between_decisions():
    """``replan="always"`` (the ablation of the plan's memory): a new plan at every
    decision; the default keeps a plan that still covers the board and repairs none here."""
    name = "lookahead[iterations=10,plan_iterations=20,start=greedy{}]"
    kept = _episode(name.format(""), robots=8, tasks=12)
    fresh = _episode(name.format(",replan=always"), robots=8, tasks=12)
    assert kept[0]["all_tasks_complete"] and fresh[0]["all_tasks_complete"]
    assert fresh[2].plans == len(fresh[1]) > 1 and fresh[2].repairs == 0
    assert kept[2].plans < fresh[2].plans
    assert "replan='always'" in repr(fresh[2])
