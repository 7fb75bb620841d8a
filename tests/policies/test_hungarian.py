"""Offline Hungarian: the planner against brute force, and the rigid execution."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from policies.common.snapshot import snapshot
from policies.hungarian import HungarianAllocator, Schedule, Visit, plan_schedule
from policies.hungarian.allocator import execute_schedule


def execute(orders, robot_xy, task_xy, speed=1.0):
    """Brute-force executor: per-robot task orders, straight lines at ``speed``, one robot per
    task at a time (a robot whose next task is held waits for its release; the robot able to
    leave first goes first, ties to the lower index). Returns (makespan s, distance m)."""
    pos = [np.asarray(p, float) for p in robot_xy]
    nxt, ready, held_until, dist = [0] * len(orders), [0.0] * len(orders), {}, 0.0
    while True:
        pending = [r for r in range(len(orders)) if nxt[r] < len(orders[r])]
        if not pending:
            return max(ready), dist

        def leave(r):
            return max(ready[r], held_until.get(orders[r][nxt[r]], 0.0))

        r = min(pending, key=lambda r: (leave(r), r))
        t0, task = leave(r), orders[r][nxt[r]]
        leg = float(np.hypot(*(np.asarray(task_xy[task], float) - pos[r])))
        dist += leg
        ready[r] = held_until[task] = t0 + leg / speed
        pos[r] = np.asarray(task_xy[task], float)
        nxt[r] += 1


def brute_force(robot_xy, task_xy, required):
    """Minimum (makespan, distance) over every valid set of orders: each task gets
    ``required[j]`` distinct robots, each robot visits its tasks in any order."""
    m, n = len(robot_xy), len(task_xy)
    best = None
    for pick in itertools.product(*(itertools.combinations(range(m), k) for k in required)):
        mine = [[j for j in range(n) if r in pick[j]] for r in range(m)]
        for orders in itertools.product(*(itertools.permutations(s) for s in mine)):
            cand = execute(orders, robot_xy, task_xy)
            best = cand if best is None or cand < best else best
    return best


def orders_of(s: Schedule):
    return [s.tasks(r) for r in range(len(s.visits))]


def test_crossing_world_by_hand():
    """R0 (0, 0), R1 (4, 0); T0 (0, 1), T1 (4, 1), two inspections each. The first Hungarian
    call sends each robot 1 m up to its own task (both close at t = 1 s); then each crosses
    to the other task, 4 m: makespan 5 s, 10 m, which brute force confirms is optimal."""
    robots, tasks = [[0, 0], [4, 0]], [[0, 1], [4, 1]]
    s = plan_schedule(robots, tasks, [2, 2], speed=1.0)
    assert orders_of(s) == [[0, 1], [1, 0]]
    assert s.visits[0] == (Visit(0, 0.0, 1.0), Visit(1, 1.0, 5.0))
    assert s.makespan == pytest.approx(5.0)
    assert brute_force(robots, tasks, [2, 2]) == pytest.approx((5.0, 10.0))


def test_matches_brute_force_on_a_tiny_world():
    robots = [[0.1, 4.5], [-3.6, 4.5], [-1.9, -0.8]]
    tasks = [[3.3, -0.9], [0.5, -4.7], [2.5, 0.4]]
    s = plan_schedule(robots, tasks, [3, 1, 2], speed=1.0)
    span, _ = brute_force(robots, tasks, [3, 1, 2])
    assert s.makespan == pytest.approx(span)
    assert s.makespan == pytest.approx(execute(orders_of(s), robots, tasks)[0])


@pytest.mark.parametrize("seed", range(6))
def test_schedules_are_valid_and_replay_exactly(seed):
    """Random tiny worlds: every inspection scheduled once by distinct robots, the plan's
    times replay exactly in the brute-force executor, and brute force is never beaten."""
    rng = np.random.default_rng(seed)
    robots = np.round(rng.uniform(-5, 5, (3, 2)), 1)
    tasks = np.round(rng.uniform(-5, 5, (3, 2)), 1)
    required = rng.integers(1, 4, 3)
    s = plan_schedule(robots, tasks, required, speed=1.0)
    orders = orders_of(s)
    for r in range(3):
        assert len(set(orders[r])) == len(orders[r])
    assert [sum(j in o for o in orders) for j in range(3)] == required.tolist()
    assert s.unscheduled.tolist() == [0, 0, 0]
    span, dist = execute(orders, robots, tasks)
    assert s.makespan == pytest.approx(span)
    assert s.makespan >= brute_force(robots, tasks, required)[0] - 1e-9
    # one robot per task at a time: visits of a task never overlap
    for j in range(3):
        spans = sorted((v.depart, v.arrive) for vs in s.visits for v in vs if v.task == j)
        assert all(a[1] <= b[0] + 1e-9 for a, b in zip(spans, spans[1:]))


def test_idle_wait_is_planned():
    """One task needing 2 inspections, robots 1 m and 2 m away: the nearer goes first; the
    other waits 1 s for it to finish, then drives its 2 m."""
    s = plan_schedule([[1, 0], [0, 2]], [[0, 0]], [2], speed=1.0)
    assert s.visits[0] == (Visit(0, 0.0, 1.0),)
    assert s.visits[1] == (Visit(0, 1.0, 3.0),)
    assert s.idle_time(1) == pytest.approx(1.0)
    assert s.makespan == pytest.approx(3.0)


def test_holding_inspected_alive_and_unschedulable():
    # robot 0 holds task 1 (5 m away): it finishes that first; it already inspected task 0
    s = plan_schedule([[0, 0], [0, 1]], [[0, 2], [5, 0]], [1, 2], inspected=[[1, 0], [0, 0]],
                      holding=[1, -1], speed=1.0, start_time=10.0)
    assert s.tasks(0)[0] == 1 and 0 not in s.tasks(0)
    assert s.visits[0][0] == Visit(1, 10.0, 15.0)
    assert sorted(s.tasks(1)) == [0, 1]
    # a retired robot gets nothing; a task needing more robots than remain stays unscheduled
    s = plan_schedule([[0, 0], [0, 1]], [[0, 2]], [2], alive=[True, False], speed=1.0)
    assert s.tasks(1) == [] and s.unscheduled.tolist() == [1]


def _schedule(visits):
    return Schedule(visits=visits, start_time=0.0, unscheduled=np.zeros(3, np.int64))


def test_executor_waits_for_its_next_task(kit):
    """Robot 1 is free, its next task (0) is held by robot 0 and task 2 is claimable, but not
    next on its schedule: it waits. Once task 0 is released, both claim their next tasks."""
    schedule = _schedule(((Visit(0, 0, 1), Visit(2, 1, 2)), (Visit(1, 0, 1), Visit(0, 1, 9))))
    obs, infos, team = kit.board_point([[1, 0], [9, 0]], [[1, 0], [9, 0], [2, 0]], [2, 0, 1],
                                       status=[1, 0], task=[0, -1], assigned=[0, -1, -1],
                                       inspected=[[0, 0, 0], [0, 1, 0]])
    snap = snapshot(team.agents, obs, infos)
    assignment, retire = execute_schedule(schedule, snap, "when_useless")
    assert assignment.tolist() == [-1, -1] and retire == ()
    obs, infos, _ = kit.board_point([[1, 0], [9, 0]], [[1, 0], [9, 0], [2, 0]], [1, 0, 1],
                                    inspected=[[1, 0, 0], [0, 1, 0]],
                                    events=[(3.0, "inspection", 0, 0)])
    assignment, _ = execute_schedule(schedule, snapshot(team.agents, obs, infos), "at_end")
    assert assignment.tolist() == [2, 0]


def test_executor_conflict_goes_to_the_earlier_visit(kit):
    obs, infos, team = kit.board_point([[0, 0], [1, 0]], [[5, 0]], [2])
    schedule = _schedule(((Visit(0, 4.0, 9.0),), (Visit(0, 2.0, 6.0),)))
    assignment, _ = execute_schedule(schedule, snapshot(team.agents, obs, infos), "at_end")
    assert assignment.tolist() == [-1, 0]


def test_retire_when_done_unless_more_arrivals(kit):
    obs, infos, team = kit.board_point([[0, 0], [3, 0]], [[0, 1]], [1])
    alloc = HungarianAllocator()
    d = kit.decide(alloc, obs, infos, team)
    assert d.actions == {"corobot_0": 1} and d.retire == ("corobot_1",)
    obs, infos, team = kit.board_point([[0, 0], [3, 0]], [[0, 1]], [1], more_arrivals=True)
    d = kit.decide(alloc, obs, infos, team)
    assert d.actions == {"corobot_0": 1} and d.retire == ()


def _rollout(**kwargs):
    import warnings

    import mrta_env
    import policies

    env = mrta_env.parallel_env(**kwargs)
    alloc = HungarianAllocator()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        metrics = policies.rollout(env, alloc, seed=0)
    return env, alloc, metrics


def test_episode_follows_the_schedule_and_retires_early(world_file):
    env, alloc, metrics = _rollout(num_robots=5, task_file=str(world_file))
    assert metrics["all_tasks_complete"] and alloc.plans == 1
    done = {a: [k for _, who, k in env.inspections if who == a] for a in env.possible_agents}
    for r, agent in enumerate(env.possible_agents):
        assert done[agent] == alloc.schedule.tasks(r)  # executed in the planned order
    retire = [e for e in env.world.events if e.kind == "retire"]
    assert len(retire) == 5
    sim = [rm["sim_time"] for rm in metrics["robots"]]
    assert min(sim) < metrics["completion_time"]  # finished robots stop their clocks


def test_late_arrivals_are_planned_when_they_come():
    """Two tasks at t = 0 and one at t = 20 s. The first plan covers the two; at the arrival
    the remainder is re-planned and the late task is inspected by 2 robots after 20 s. No
    robot retires before the arrival, although its first schedule is done."""
    tasks = [{"x": 0, "y": -6, "inspections": 2, "arrival_time": 0},
             {"x": 3, "y": -5, "inspections": 1, "arrival_time": 0},
             {"x": -4, "y": 4, "inspections": 2, "arrival_time": 20}]
    env, alloc, metrics = _rollout(num_robots=3, tasks=tasks, arrivals="scheduled")
    assert metrics["all_tasks_complete"]
    assert alloc.plans == 2
    late = [(t, who) for t, who, k in env.inspections if k == 2]
    assert len(late) == 2 and all(t > 20 for t, _ in late)
    retire = [e.time for e in env.world.events if e.kind == "retire"]
    assert len(retire) == 3 and min(retire) >= 20


@pytest.mark.parametrize("robots,world", [(5, "t12_w00"), (20, "t24_w03")])
def test_in_the_kinematic_model_the_schedule_is_what_online_re_solving_does(robots, world):
    """``plan_schedule`` simulates straight legs at the top speed and solves the free robots'
    assignment at every closure, which is what the online Hungarian does at every decision;
    in the kinematic model the legs take exactly the planned time, so both make the same
    inspections at the same times (they differ in when robots retire: schedule done against
    useless). In physics the legs take longer than planned and the two part."""
    import policies
    from mrta_env.worlds import path

    logs = []
    for name in ("hungarian", "hungarian_online"):
        alloc = policies.make_allocator(name)
        env = policies.make_env(alloc, num_robots=robots, task_file=str(path(world)),
                                motion="kinematic")
        policies.rollout(env, alloc, seed=0)
        logs.append(env.inspections)
    assert logs[0] == logs[1] and len(logs[0]) > 40
