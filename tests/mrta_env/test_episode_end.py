"""Every episode ends, and says how (issue 35): a failure of a retired robot, the guard on a
clock that stops, the bound on one step's work, the end reason and its flags."""

from __future__ import annotations

import pytest

import mrta_env
import policies
from baselines.bench.fuzz import wall_limit
from baselines.grid import episode_seed
from mrta_env.sim.faults import FaultClock
from policies.rollout import with_boards

ONE_TASK = [{"x": 3.0, "y": 0.0, "inspections": 1}]


@pytest.mark.parametrize("motion", ["kinematic", "physics"])
def test_a_failure_scheduled_for_a_retired_robot_means_nothing(motion):
    # robot 1 retires at t = 0 and was to fail at 5 s: the fault clock looked only at robots
    # in play, kept that time for ever, and the kinematic clock stopped at 5 s
    env = mrta_env.parallel_env(num_robots=3, tasks=ONE_TASK, motion=motion,
                                faults={"schedule": [(5.0, 1)]}, auto_retire=False,
                                observation="none", max_time=60.0)
    env.reset(seed=0)
    env.retire("corobot_1")
    with wall_limit(20):
        for _ in range(50):
            if not env.agents or env.world.time > 10.0:
                break
            env.step({})
    assert env.world.time > 10.0 or not env.agents
    assert env.metrics()["failure_events"] == []  # nothing happened to the retired robot
    assert env.world.faults.next_time == float("inf")


def test_the_issue_s_evaluate_case_finishes():
    # `mrta evaluate --policies hungarian --robots 20 --tasks 6 --worlds 2 --motion kinematic
    # --failures 1 --failure-time 5` hung: robot 1 retires (an empty schedule) before 5 s
    # (with the grid's seeds: world 1's hung)
    for world in (0, 1):
        alloc = policies.make_allocator("hungarian")
        env = policies.make_env(alloc, num_robots=20,
                                task_file=mrta_env.worlds.path(f"t06_w{world:02d}"),
                                motion="kinematic", faults={"schedule": [(5.0, 1)]})
        with wall_limit(30):
            m = policies.rollout(env, alloc, seed=episode_seed(0, 20, 6, world))
        assert m["all_tasks_complete"] and m["time"] > 5.0


def test_a_clock_due_for_ever_is_a_clear_error_naming_what_is_due(monkeypatch):
    # put the old fault clock back (a robot leaving play kept its failure time): the
    # kinematic model must say that time stopped, and why, instead of hanging
    from mrta_env.sim.guards import StalledClockError

    monkeypatch.setattr(FaultClock, "clear", lambda self, robot: None)
    env = mrta_env.parallel_env(num_robots=3, tasks=ONE_TASK, motion="kinematic",
                                faults={"schedule": [(5.0, 1)]}, auto_retire=False,
                                observation="none")
    env.reset(seed=0)
    env.retire("corobot_1")
    with wall_limit(30), pytest.raises(StalledClockError,
                                       match=r"t = 5\.0 s.*a failure of robot 1 \(RETIRED\)"):
        for _ in range(50):
            env.step({})


@pytest.mark.parametrize("coordination", ["ideal", "distributed"])
def test_no_task_done_is_not_all_tasks_complete(coordination):
    # every robot fails before the scheduled task arrives: the episode is over (nobody is in
    # play), with a task that never arrived, and said all_tasks_complete = True
    tasks = [{"x": 3.0, "y": 0.0, "inspections": 1, "arrival_time": 30.0}]
    alloc = policies.make_allocator("greedy")
    env = policies.make_env(alloc, num_robots=2, tasks=tasks, arrivals="scheduled",
                            motion="kinematic", coordination=coordination,
                            faults={"schedule": [(5.0, 0), (6.0, 1)]})
    m = policies.rollout(env, alloc, seed=0)
    assert m["tasks_completed"] == 0
    assert not m["all_tasks_complete"] and not m["truncated"]
    assert m["end_reason"] == "stranded" and m["stranded_by"] == ["failures"]


def test_a_stranded_end_names_retirements():
    # the allocator retires robot 1 at once; the task needs two inspections and robot 0
    # alone can give one: stranded by the retirement, at once, not left to run to max_time
    env = mrta_env.parallel_env(num_robots=2, tasks=[{"x": 3.0, "y": 0.0, "inspections": 2}],
                                motion="kinematic", auto_retire=False, observation="none")
    env.reset(seed=0)
    env.retire("corobot_1")
    while env.agents:
        env.step({"corobot_0": 1} if env.world.free[0] and env.world.may_claim(0, 0) else {})
    m = env.metrics()
    assert m["end_reason"] == "stranded" and m["stranded_by"] == ["retirements"]
    assert not m["truncated"] and m["time"] < 60.0


def test_metrics_mid_episode_say_running_and_at_max_time_truncated():
    env = mrta_env.parallel_env(num_robots=2, tasks=ONE_TASK, motion="kinematic",
                                max_time=2.0, observation="none")
    env.reset(seed=0)
    assert env.metrics()["end_reason"] == "running"
    while env.agents:
        env.step({})
    m = env.metrics()
    assert m["end_reason"] == "truncated" and m["truncated"] and m["stranded_by"] == []


@pytest.mark.parametrize("motion,limit", [("kinematic", 1000), ("physics", 200)])
def test_a_step_of_a_partitioned_team_with_a_huge_max_time_returns(motion, limit,
                                                                   monkeypatch):
    # a radio range of 2 m cuts robot 0 (which knows the tasks) off from the rest: nothing
    # can happen any more, and with max_time = 1e12 s one step ran (almost) for ever
    monkeypatch.setattr(f"mrta_env.sim.{motion}.STEP_WORK_LIMIT", limit)
    alloc = policies.make_allocator("greedy")
    env = policies.make_env(alloc, num_robots=6, task_file=mrta_env.worlds.path("t06_w01"),
                            motion=motion, coordination="distributed", radio={"range": 2.0},
                            max_time=1e12)
    team = policies.as_distributed(alloc)
    obs, infos = env.reset(seed=0)
    team.reset(policies.TeamSpec.from_env(env), seed=0)
    with wall_limit(60):
        for _ in range(60):
            obs, _, _, _, infos = policies.apply_decision(env, team.decide(obs, infos))
    assert 0.0 < env.world.time < 1e12 and env.agents


def _finished_by_definition(w) -> bool:
    """The docstring of ``World.finished``, read literally (every robot's stranded count)."""
    import math

    import numpy as np
    if not np.count_nonzero(w.alive):
        return True
    if not math.isinf(w.arrivals.next_time):
        return False
    return not np.count_nonzero(w.board.active & ~w.stranded)


STRANDS = [{"x": 6.0, "y": 0.0, "inspections": 5}, {"x": -3.0, "y": 2.0, "inspections": 2},
           {"x": 1.0, "y": -4.0, "inspections": 3}]


@pytest.mark.parametrize("failures", [None, {"schedule": [(1.0, 0), (9.0, 2)]}])
def test_finished_matches_its_definition_at_every_step(failures):
    # World.finished skips the stranded matrix while every robot is in play (a task is then
    # stranded only if it needs more inspections than there are robots, which construction
    # refuses); with failures (the 5-inspection task strands at 1 s) and retirements it must
    # still agree with the definition
    world = {"task_file": str(mrta_env.worlds.path("t12_w01"))}
    checked, ends = 0, set()
    for name in ("greedy[retire=when_useless]", "hungarian"):
        for tasks in (world, {"tasks": STRANDS}):
            alloc = policies.make_allocator(name)
            env = policies.make_env(alloc, num_robots=5, motion="kinematic", **tasks,
                                    **({"faults": failures} if failures else {}))
            obs, infos = env.reset(seed=3, options=policies.reset_options(alloc) or None)
            alloc.reset(policies.TeamSpec.from_env(env), seed=3)
            while env.agents:
                assert env.world.finished == _finished_by_definition(env.world)
                decision = alloc.decide(obs, with_boards(env, infos))
                obs, _, _, _, infos = policies.apply_decision(env, decision)
                checked += 1
            assert env.world.finished == _finished_by_definition(env.world)
            ends.add(env.world.end_reason())
    assert checked > 20
    assert ends == ({"complete"} if failures is None else {"stranded"})
