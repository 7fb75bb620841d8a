"""Heterogeneous teams, their speeds (issue 34): each robot's top speed in both motion models,
bad speeds refused by name, and the allocators' travel-time cost."""

from __future__ import annotations

import pytest

import mrta_env
import policies
from mrta_env.config import ConfigError

ONE_TASK = [{"x": 5.0, "y": 0.0, "inspections": 1}]


def _inspected_at(motion: str, speed: float) -> float:
    env = mrta_env.parallel_env(num_robots=1, start_poses=[(0.0, 0.0, 0.0)], tasks=ONE_TASK,
                                motion=motion, team={"speeds": [speed]}, observation="none")
    env.reset(seed=0)
    env.step({"corobot_0": 1})
    while env.agents:
        env.step({})
    ((t, _, _),) = env.world.inspections
    return t


def test_the_kinematic_model_drives_each_robot_at_its_speed():
    assert _inspected_at("kinematic", 0.5) == pytest.approx(10.0)
    assert _inspected_at("kinematic", 0.2) == pytest.approx(25.0)


def test_the_physics_model_caps_each_robot_at_its_speed():
    fast, slow = _inspected_at("physics", 0.5), _inspected_at("physics", 0.25)
    assert 9.0 < fast < 10.5  # 5 m at 0.5 m/s, accelerating and slowing near the goal
    assert 1.8 < slow / fast < 2.2


@pytest.mark.parametrize("speeds, field", [
    ([0.5, -0.1], r"team\.speeds\[1\]"), ([0.5, float("nan")], r"team\.speeds\[1\]"),
    ([0.5], "team.speeds has 1 speeds for 2 robots"), ([0.5, 0.9], r"team\.speeds\[1\]"),
])
def test_bad_speeds_are_refused_by_name(speeds, field):
    with pytest.raises(ConfigError, match=field):
        mrta_env.parallel_env(num_robots=2, tasks=ONE_TASK, team={"speeds": speeds},
                              motion="kinematic")


def test_speeds_need_the_ideal_mode_and_not_kinematic_speed():
    with pytest.raises(ConfigError, match="team.speeds needs coordination='ideal'"):
        mrta_env.parallel_env(num_robots=2, tasks=ONE_TASK, team={"speeds": [0.5, 0.2]},
                              coordination="distributed", motion="kinematic")
    with pytest.raises(ConfigError, match="not both"):
        mrta_env.parallel_env(num_robots=2, tasks=ONE_TASK, team={"speeds": [0.5, 0.2]},
                              kinematic={"speed": 0.3}, motion="kinematic")


@pytest.mark.parametrize("name", ["greedy", "auction", "hungarian", "hungarian_online",
                                  "spatial_queue"])
def test_the_allocators_send_the_robot_that_arrives_first(name):
    # robot 0 (0.5 m/s) is 4 m from the task, robot 1 (0.1 m/s) 2 m: by distance robot 1
    # would go (20 s), by travel time robot 0 (8 s)
    alloc = policies.make_allocator(name)
    env = policies.make_env(alloc, num_robots=2, motion="kinematic",
                            tasks=[{"x": 0.0, "y": 0.0, "inspections": 1}],
                            start_poses=[(-4.0, 0.0, 0.0), (2.0, 0.0, 3.14)],
                            team={"speeds": [0.5, 0.1]})
    m = policies.rollout(env, alloc, seed=0)
    claims = [e.robot for e in env.world.events if e.kind == "claim"]
    assert claims == [0] and m["completion_time"] == pytest.approx(8.0)


def test_an_allocator_without_speeds_is_refused_in_a_mixed_team():
    # lookahead handles speeds since issue 34; cbba declares no scenario feature
    alloc = policies.make_allocator("cbba")
    env = policies.make_env(alloc, num_robots=2, tasks=ONE_TASK, motion="kinematic",
                            team={"speeds": [0.5, 0.2]})
    with pytest.raises(policies.UnsupportedScenarioError, match="cbba.*'speeds'"):
        policies.rollout(env, alloc, seed=0)
