"""Lookahead in the scenario worlds (issue 34): its plans are judged by the episode's
objective, each robot at its own speed, a visit that cannot end before its task's deadline
skipped; in the thesis's world nothing changes."""

from __future__ import annotations

import math

import pytest

import mrta_env
import policies
from mrta_env import TaskSpec
from mrta_env.worlds import find_worlds, scenario_dir
from policies.lookahead import LookaheadAllocator
from policies.lookahead.build import scenario_plan
from policies.lookahead.plan import PlanState, Scenario, evaluate, execute


def _state(ready=(0.0, 0.0), need=(1, 1), dwell=1.0) -> PlanState:
    """Two free robots at places 2 and 3; tasks 0 and 1 (distances in m: robot 0 is 4 m
    from task 0 and 10 m from task 1, robot 1 is 2 m from task 0 and 8 m from task 1; the
    tasks are 6 m apart)."""
    dist = [[0.0, 6.0], [6.0, 0.0], [4.0, 10.0], [2.0, 8.0]]
    return PlanState(now=0.0, speed=0.5, dwell=dwell, dist=dist, place=[2, 3],
                     ready=list(ready), holding=[-1, -1], need=list(need),
                     banned=[set(), set()])


def _scenario(objective="makespan", inv=(2.0, 2.0), weight=(1.0, 1.0),
              deadline=(math.inf, math.inf), left=(1, 1), hard=True) -> Scenario:
    return Scenario(objective=objective, inv=list(inv), weight=list(weight),
                    deadline=list(deadline), left=list(left), hard=hard, miss=1000.0)


def test_each_robot_drives_at_its_own_speed_in_the_plan():
    state = _state()
    state.scenario = _scenario(inv=(2.0, 10.0))  # 0.5 m/s and 0.1 m/s
    finish = [0.0, 0.0]
    makespan, total, critical = execute(state, [[0], [1]], finish)
    # robot 0: 4 m / 0.5 m/s + 1 s; robot 1: 8 m / 0.1 m/s + 1 s
    assert finish == [9.0, 81.0] and makespan == 81.0 and critical == 1
    assert total == 90.0
    state.scenario = None  # the thesis's world: every robot at 0.5 m/s
    assert execute(state, [[0], [1]])[0] == 17.0


def test_a_visit_that_cannot_end_before_the_deadline_is_skipped_and_counted_missed():
    state = _state(need=(1, 1))
    # robot 0 could end task 1 at 10 / 0.5 + 1 = 21 s: too late for a deadline of 21 s
    state.scenario = _scenario(objective="missed_weighted", deadline=(math.inf, 21.0),
                               weight=(1.0, 4.0))
    finish = [0.0, 0.0]
    cost, makespan, _ = evaluate(state, [[1, 0], []], 2, finish)
    # task 1 skipped: robot 0 goes straight to task 0 (4 m: 9 s)
    assert finish[0] == 9.0 and makespan == 9.0
    # weighted mean over the open tasks: (1 x 9 s + 4 x 1000 s x 2 (missed, and its miss))
    assert cost == pytest.approx((9.0 + 4 * 1000.0 + 4 * 1000.0) / 5.0)
    # robot 1 makes it (8 m: 17 s < 21 s) and the plan that sends it is cheaper
    better, _, _ = evaluate(state, [[0], [1]], 2)
    assert better < cost


def test_the_weighted_objective_prefers_finishing_the_heavier_task_first():
    # one robot, task 0 2 m to one side, task 1 (priority 5) 3 m to the other
    state = PlanState(now=0.0, speed=0.5, dwell=1.0,
                      dist=[[0.0, 5.0], [5.0, 0.0], [2.0, 3.0]], place=[2], ready=[0.0],
                      holding=[-1], need=[1, 1], banned=[set()])
    state.scenario = _scenario(objective="weighted_completion", inv=(2.0,), weight=(1.0, 5.0))
    light_first, span_light, _ = evaluate(state, [[0, 1]], 1)
    heavy_first, span_heavy, _ = evaluate(state, [[1, 0]], 1)
    # light first: task 0 at 5 s, task 1 at 5 + 10 + 1 = 16 s; heavy first: 7 s and 18 s
    assert light_first == pytest.approx((5.0 + 5 * 16.0) / 6)
    assert heavy_first == pytest.approx((18.0 + 5 * 7.0) / 6)
    assert heavy_first < light_first and span_heavy > span_light  # the makespan would not


def test_the_scenario_construction_covers_every_inspection_and_skips_the_hopeless():
    state = _state(need=(2, 1))
    state.scenario = _scenario(objective="missed_weighted", deadline=(5.0, math.inf),
                               left=(2, 1))
    for rule in ("cost", "deadline"):
        lists = scenario_plan(state, rule)
        # task 0 cannot be inspected in time by anyone (robot 1: 2 m / 0.5 + 1 = 5 s);
        # its two inspections still go in the plan, last
        assert sorted(j for mine in lists for j in mine) == [0, 0, 1]
        assert all(len(set(mine)) == len(mine) for mine in lists)
    with pytest.raises(ValueError, match="unknown scenario rule"):
        scenario_plan(state, "weather")


def test_in_the_thesis_world_the_plans_are_judged_as_before():
    alloc = policies.make_allocator("lookahead")
    env = policies.make_env(alloc, num_robots=5, motion="kinematic",
                            task_file=str(mrta_env.worlds.path("t06_w00")))
    seen = []
    original = alloc._scenario_of

    def spy(snap):
        seen.append(original(snap))
        return seen[-1]

    alloc._scenario_of = spy
    policies.rollout(env, alloc, seed=1)
    assert seen and all(s is None for s in seen)


def test_a_priority_blind_lookahead_plans_for_the_makespan():
    tasks = (TaskSpec(-2.0, 0.0, 1, deadline=40.0), TaskSpec(3.0, 0.0, 1, priority=5.0))
    blind = LookaheadAllocator(priority_aware=False)
    assert "priority_aware=False" in repr(blind)
    env = policies.make_env(blind, num_robots=1, tasks=tasks, motion="kinematic",
                            start_poses=[(0.0, 0.0, 0.0)], objective="missed_weighted")
    policies.rollout(env, blind, seed=0)
    assert [e.task for e in env.world.events if e.kind == "claim"] == [0, 1]
    with pytest.raises(ValueError, match="priority_aware"):
        LookaheadAllocator(priority_aware="yes")


def test_the_faster_robot_is_sent_when_speeds_differ():
    # robot 0 (0.5 m/s) is 4 m from the task (8 s), robot 1 (0.1 m/s) 2 m (20 s)
    alloc = policies.make_allocator("lookahead")
    env = policies.make_env(alloc, num_robots=2, motion="kinematic",
                            tasks=[{"x": 0.0, "y": 0.0, "inspections": 1}],
                            start_poses=[(-4.0, 0.0, 0.0), (2.0, 0.0, 3.14)],
                            team={"speeds": [0.5, 0.1]})
    m = policies.rollout(env, alloc, seed=0)
    assert [e.robot for e in env.world.events if e.kind == "claim"] == [0]
    assert m["completion_time"] == pytest.approx(8.0 + env.config.inspection.dwell_time,
                                                 abs=0.2)


def test_on_shipped_deadline_worlds_lookahead_misses_less_than_greedy():
    files = find_worlds(scenario_dir("deadlines"), (12,))[12][:3]
    totals: dict[str, float] = {}
    for name in ("lookahead", "greedy", "hungarian_online"):
        totals[name] = 0.0
        for f in files:
            alloc = policies.make_allocator(name)
            env = policies.make_env(alloc, num_robots=5, task_file=str(f), motion="kinematic",
                                    objective="missed_weighted")
            totals[name] += policies.rollout(env, alloc, seed=0)["missed_weighted"]
    assert totals["lookahead"] < min(totals["greedy"], totals["hungarian_online"]), totals
