"""Robot failures: scheduled, random, empty batteries; release of the failed robot's task."""

from __future__ import annotations

import math

import pytest

import mrta_env
import policies
from mrta_env.config import ConfigError
from policies.rollout import send


def test_a_scheduled_failure_stops_the_robot_and_its_clock():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w01"),
                                faults={"schedule": [(12.0, 1)]})
    metrics = policies.rollout(env, policies.make_allocator("greedy"), seed=0)
    assert metrics["failure_events"] == [{"robot": "corobot_1", "time": pytest.approx(12.0),
                                    "reason": "scheduled"}]
    robot = metrics["robots"][1]
    assert robot["sim_time"] == pytest.approx(12.0) and robot["failed_at"] == pytest.approx(12)
    assert all(t <= 12.0 + 1e-9 for t, a, _ in env.inspections if a == "corobot_1")


def test_ideal_mode_releases_the_failed_holders_task_and_others_complete_it():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w03"),
                                motion="kinematic")
    obs, infos = env.reset(seed=0)
    alloc = policies.make_allocator("greedy")
    alloc.reset(policies.TeamSpec.from_env(env), 0)
    obs, _, _, _, infos = env.step(alloc.decide(obs, infos).actions)
    holder = next(i for i in range(5) if env.world.task[i] >= 0)
    task = int(env.world.task[holder])
    env.fail(f"corobot_{holder}")
    assert env.world.board.assigned[task] == -1  # released at once
    while env.agents:
        obs, _, _, _, infos = env.step(alloc.decide(obs, infos).actions)
    m = env.metrics()
    assert m["tasks_released"][0]["task"] == task and m["all_tasks_complete"]
    with pytest.raises(ValueError, match="already out of play"):
        env.fail(f"corobot_{holder}")


def test_distributed_teammates_release_a_silent_holders_task_after_the_timeout():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w03"),
                                motion="kinematic", coordination="distributed",
                                distributed={"heartbeat_timeout": 2.0})
    policies_team = policies.as_distributed(policies.make_allocator("greedy"))
    obs, infos = env.reset(seed=0)
    policies_team.reset(policies.TeamSpec.from_env(env), 0)
    world = env.world
    while not (world.task >= 0).any():
        decision = policies_team.decide(obs, infos)
        send(env, decision)
        obs, _, _, _, infos = env.step(decision.actions)
    holder = int(next(i for i in range(5) if world.task[i] >= 0))
    task = int(world.task[holder])
    failed_at = world.time
    env.fail(f"corobot_{holder}")
    assert world.coordination.beliefs.holder[(holder + 1) % 5, task] == holder  # not noticed yet
    while env.agents:
        decision = policies_team.decide(obs, infos)
        send(env, decision)
        obs, _, _, _, infos = env.step(decision.actions)
    m = env.metrics()
    release = [r for r in m["tasks_released"] if r["task"] == task]
    assert release and release[0]["time"] >= failed_at + 2.0 - 1e-9
    assert release[0]["time"] <= failed_at + 2.0 + 0.6  # at the next heartbeat check
    assert m["all_tasks_complete"] or m["tasks_stranded"]


def test_battery_stop_with_a_tiny_battery_stops_the_robot():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w00"),
                                robot={"battery_capacity": 0.01}, faults={"battery_stop": True},
                                motion="kinematic", max_time=300.0)
    metrics = policies.rollout(env, policies.make_allocator("greedy"), seed=0)
    reasons = {f["reason"] for f in metrics["failure_events"]}
    assert reasons == {"battery"}
    capacity_j = 0.01 * 3600
    for robot in metrics["robots"]:  # each stopped within a few joules of empty
        assert robot["energy"] == pytest.approx(capacity_j, abs=1.0)
        assert robot["battery_left"] == pytest.approx(0.0, abs=0.03)


def test_random_failures_are_seeded():
    def times(seed):
        env = mrta_env.parallel_env(num_robots=6, task_file=mrta_env.worlds.path("t12_w04"),
                                    motion="kinematic", faults={"rate": 60.0})
        m = policies.rollout(env, policies.make_allocator("greedy"), seed=seed)
        return [f["time"] for f in m["failure_events"]]
    assert times(1) == times(1) and times(1) != times(2)


def test_failing_the_only_robot_that_can_finish_a_task_strands_it():
    tasks = [{"x": 0.0, "y": 0.0, "inspections": 2}]
    env = mrta_env.parallel_env(num_robots=2, tasks=tasks, motion="kinematic",
                                faults={"schedule": [(0.5, 1)]})
    metrics = policies.rollout(env, policies.make_allocator("greedy"), seed=0)
    assert metrics["tasks_stranded"] == 1 and not metrics["truncated"]
    assert metrics["time"] < 100  # the episode ends: nothing more can happen


@pytest.mark.parametrize("faults, message", [
    ({"schedule": [(-1.0, 0)]}, "faults.schedule time must be >= 0"),
    ({"schedule": [(math.nan, 0)]}, "faults.schedule time must be a finite number"),
    ({"schedule": [(5.0, 7)]}, "names robot 7"),
    ({"schedule": [(5.0,)]}, "must have 2 entries"),
    ({"rate": -1.0}, "faults.rate"),
    ({"failed_robots": "vanish"}, "faults.failed_robots"),
])
def test_bad_fault_configs_name_the_problem(faults, message):
    with pytest.raises(ConfigError, match=message):
        mrta_env.parallel_env(num_robots=2, tasks=[{"x": 0, "y": 0, "inspections": 1}],
                              faults=faults)
