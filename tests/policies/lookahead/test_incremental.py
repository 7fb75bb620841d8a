"""The incremental evaluation of plan changes (policies.lookahead.incremental) against whole
simulations, and the fast constructions (policies.lookahead.build) against the policies they
simulate."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

import mrta_env
import policies
from policies.common.snapshot import snapshot
from policies.lookahead.build import greedy_plan, hungarian_plan
from policies.lookahead.incremental import Trace, nearest_robots
from policies.lookahead.plan import execute, greedy_completion, plan_state
from policies.rollout import with_boards

from .boards import random_state


def _change(state, lists, rnd):
    """A random change of one to three robots' lists (moves, swaps, reversals, drops),
    each list keeping distinct tasks it may plan; returns the robots changed."""
    robots = [r for r in range(state.m) if state.ready[r] < math.inf]
    changed = set()
    for _ in range(rnd.randint(1, 3)):
        a = rnd.choice(robots)
        if not lists[a]:
            continue
        la, p = lists[a], rnd.randrange(len(lists[a]))
        b = rnd.choice(robots)
        lb, kind = lists[b], rnd.random()
        if kind < 0.4 and (b == a or (la[p] not in lb and la[p] not in state.banned[b])):
            j = la.pop(p)
            lb.insert(rnd.randint(0, len(lb)), j)
        elif kind < 0.6 and b != a and lb:
            q = rnd.randrange(len(lb))
            if (lb[q] not in la and la[p] not in lb and la[p] not in state.banned[b]
                    and lb[q] not in state.banned[a]):
                la[p], lb[q] = lb[q], la[p]
        elif kind < 0.8:
            q = rnd.randint(p, len(la))
            la[p:q] = la[p:q][::-1]
        else:
            la.pop(p)
        changed.update((a, b))
    return sorted(changed)


@pytest.mark.parametrize("grid", [False, True])
def test_incremental_evaluation_is_the_whole_simulation(grid):
    """Every robot's occupations (task, times, claims) and the makespan exactly as a whole
    simulation gives them, over random changes accepted or not; ``grid`` puts every
    position on a 1 m grid, so that equal distances and simultaneous events test the ties."""
    checked = 0
    for seed in range(6):
        rng = np.random.default_rng(seed)
        state = random_state(rng, m=int(rng.integers(8, 30)), n=int(rng.integers(6, 25)),
                             grid=grid, dwell=float(rng.choice([0.0, 1.0])))
        lists = hungarian_plan(state)
        trace, whole = Trace.build(state, lists)
        makespan, total, _ = execute(state, lists)
        assert whole.makespan == makespan and whole.total == pytest.approx(total)
        simulated = Trace(state).evaluate(lists, state.in_play(), whole=True)
        assert simulated.occ == whole.occ and simulated.makespan == makespan
        rnd = random.Random(seed)
        for _ in range(120):
            before = [list(x) for x in lists]
            changed = _change(state, lists, rnd)
            delta = trace.evaluate(lists, changed)
            fresh, again = Trace.build(state, lists)
            assert delta.makespan == again.makespan == execute(state, lists)[0]
            assert delta.total == pytest.approx(again.total, rel=1e-12)
            assert delta.critical == again.critical
            for r in state.in_play():
                assert delta.occ.get(r, trace.occ[r]) == fresh.occ[r]
            assert delta.units <= again.units + sum(len(x) for x in before) + state.m
            checked += 1
            if rnd.random() < 0.5:
                trace.commit(lists, delta)
            else:
                lists[:] = before
    assert checked == 6 * 120


def test_a_change_late_in_one_list_replays_little():
    """Moving the last entry of the critical robot's list to its end again (no change
    at all) and to another robot's end costs far fewer units than the whole plan."""
    rng = np.random.default_rng(3)
    state = random_state(rng, m=60, n=60)
    lists = greedy_plan(state)
    trace, whole = Trace.build(state, lists)
    a = whole.critical
    b = next(r for r in state.in_play() if r != a and lists[a][-1] not in lists[r]
             and lists[a][-1] not in state.banned[r])
    lists[b].append(lists[a].pop())
    delta = trace.evaluate(lists, [a, b])
    assert delta.units < whole.units / 4
    assert trace.evaluate(trace.lists, []).units == 0


def test_nearest_robots_holds_the_seed_and_the_nearest():
    rng = np.random.default_rng(1)
    state = random_state(rng, m=30, n=20)
    lists = greedy_plan(state)
    robots = state.in_play()
    got = nearest_robots(state, lists, robots, robots[0], 6)
    assert robots[0] in got and len(got) == 6 and got == sorted(got)
    assert set(got) <= set(robots)
    assert nearest_robots(state, lists, robots, robots[0], 500) == sorted(robots)


def _start(robots, world, name="greedy"):
    allocator = policies.make_allocator(name)
    env = policies.make_env(allocator, num_robots=robots, motion="kinematic",
                            task_file=str(mrta_env.worlds.path(world)))
    completion = policies.rollout(env, allocator, seed=0)["completion_time"]
    obs, infos = env.reset(seed=0)
    snap = snapshot(tuple(env.possible_agents), obs, with_boards(env, infos))
    return plan_state(snap, speed=0.5, dwell=0.0), completion


@pytest.mark.parametrize("robots, world", [(10, "t12_w00"), (20, "t24_w03"), (5, "t18_w02")])
def test_fast_constructions_are_the_policies_they_simulate(robots, world):
    """The greedy plan is the greedy completion's, list for list; each plan executed in the
    planning model takes its policy's kinematic completion time."""
    state, greedy_time = _start(robots, world, "greedy")
    lists = [[] for _ in range(state.m)]
    greedy_completion(state, lists)
    assert greedy_plan(state) == lists
    assert execute(state, lists)[0] == pytest.approx(greedy_time, abs=1e-6)
    state, hungarian_time = _start(robots, world, "hungarian_online")
    assert execute(state, hungarian_plan(state))[0] == pytest.approx(hungarian_time,
                                                                     abs=1e-6)
