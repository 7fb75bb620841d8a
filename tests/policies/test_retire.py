"""When robots stop: the allocators' retire rules and the env's ``auto_retire``."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env import ConfigError
from policies import RuleWarning

# One task needing two inspections, robot 0 two metres from it, robot 1 ten metres. Any
# allocator sends robot 0 first; once it has inspected the task it can do nothing more (the
# only task on the board is inspected by it), while robot 1 still has to drive there.
TASK = [{"x": 0.0, "y": -6.0, "inspections": 2}]
POSES = [(0.0, -4.0, -np.pi / 2), (0.0, 4.0, -np.pi / 2)]


def episode(name: str, **env_kwargs):
    alloc = policies.make_allocator(name)
    env = policies.make_env(alloc, num_robots=2, tasks=TASK, start_poses=POSES, **env_kwargs)
    metrics = policies.rollout(env, alloc, seed=0)
    assert metrics["all_tasks_complete"]
    first = min(t for t, agent, _ in env.inspections if agent == "corobot_0")
    retired = {e.robot: e.time for e in env.world.events if e.kind == "retire"}
    return env, metrics, first, retired


@pytest.mark.parametrize("name", ["greedy", "auction", "spatial_queue[retire=at_end]",
                                  "hungarian[retire=at_end]"])
def test_at_end_every_clock_runs_to_the_completion_time(name):
    env, metrics, first, retired = episode(name)
    assert env.config.auto_retire is False and retired == {}
    for robot in metrics["robots"]:
        assert robot["sim_time"] == metrics["completion_time"]
    assert metrics["mean_sim_time"] == metrics["completion_time"]
    assert metrics["robots"][0]["idle_time"] > 0  # it waited, free, after its inspection
    assert first < metrics["completion_time"] - 5.0


@pytest.mark.parametrize("name", ["greedy[retire=when_useless]", "spatial_queue",
                                  "hungarian", "hungarian_online"])
def test_when_useless_a_robot_stops_at_its_last_useful_inspection(name):
    env, metrics, first, retired = episode(name)
    assert env.config.auto_retire is True
    assert retired[0] == pytest.approx(first)  # the same control tick
    assert metrics["robots"][0]["sim_time"] == pytest.approx(first)
    assert metrics["robots"][1]["sim_time"] == metrics["completion_time"]


def test_same_claims_either_way_but_an_idle_robot_is_an_obstacle():
    """The same inspections in the same order; under "at_end" robot 0 waits, free, where it
    backed off from the task (1 m north, in robot 1's way), while a retired robot is lifted
    off the floor (``retired_robots="remove"``): robot 1 has to drive around it."""
    env_a, at_end, _, _ = episode("greedy")
    env_u, useless, _, _ = episode("greedy[retire=when_useless]")
    assert [(a, k) for _, a, k in env_a.inspections] == [(a, k) for _, a, k in
                                                           env_u.inspections]
    assert at_end["completion_time"] > useless["completion_time"]
    assert at_end["mean_sim_time"] > useless["mean_sim_time"]


def test_a_when_useless_allocator_retires_robots_the_env_keeps():
    """An env stepped by hand (no reset options) with ``auto_retire=False``: the allocator
    retires a useless robot itself at its next decision point (here the same tick: robot 1
    gets the task then)."""
    alloc = policies.make_allocator("greedy[retire=when_useless]")
    env = policies.make_env(alloc, num_robots=2, tasks=TASK, start_poses=POSES,
                            auto_retire=False)
    obs, infos = env.reset(seed=0)
    alloc.reset(policies.TeamSpec.from_env(env), seed=0)
    while env.agents:
        obs, _, _, _, infos = policies.apply_decision(env, alloc.decide(obs, infos))
    first = min(t for t, agent, _ in env.inspections if agent == "corobot_0")
    retired = {e.robot: e.time for e in env.world.events if e.kind == "retire"}
    assert env.world.auto_retire is False
    assert retired[0] >= first and env.metrics()["robots"][0]["sim_time"] == retired[0]


@pytest.mark.parametrize("name", ["greedy", "greedy[retire=when_useless]", "auction",
                                  "spatial_queue", "spatial_queue[retire=at_end]"])
@pytest.mark.parametrize("motion", ["kinematic", "physics"])
def test_however_the_env_is_built_one_allocator_gives_one_episode(name, motion, recwarn):
    """A plain PettingZoo env (``auto_retire=True`` by default, full observations) and the
    one :func:`policies.make_env` builds give the same episode: rollout carries out the
    allocator's retire rule at the reset, with no warning."""
    world = {"num_robots": 5, "task_file": str(mrta_env.worlds.path("t06_w01")),
             "motion": motion}
    plain = policies.rollout(mrta_env.parallel_env(**world), policies.make_allocator(name),
                             seed=3)
    made_for = policies.make_allocator(name)
    built = policies.rollout(policies.make_env(made_for, **world), made_for, seed=3)
    assert plain == built
    assert not [w for w in recwarn if issubclass(w.category, RuleWarning)]


def test_rollout_warns_when_a_wrapper_drops_the_allocators_rule():
    class DropsOptions:
        """A wrapper whose reset forgets the options it is given."""

        def __init__(self, env):
            self._env = env

        def __getattr__(self, name):
            return getattr(self._env, name)

        def reset(self, seed=None, options=None):
            return self._env.reset(seed=seed)

    env = DropsOptions(mrta_env.parallel_env(num_robots=2, tasks=TASK, start_poses=POSES))
    with pytest.warns(RuleWarning, match="auto_retire: the env has True.*needs False"):
        policies.rollout(env, policies.make_allocator("greedy"), seed=0)


def test_reset_options_and_defaults_per_allocator():
    want = {"spatial_queue": "when_useless", "greedy": "at_end", "auction": "at_end",
            "hungarian": "when_useless", "hungarian_online": "when_useless",
            "random": "when_useless", "lookahead": "when_useless"}
    for name, rule in want.items():
        alloc = policies.make_allocator(name)
        assert alloc.retire == rule == policies.spec(name).retire
        assert policies.reset_options(alloc) == {"auto_retire": rule == "when_useless"}
    assert policies.reset_options(object()) == {}  # a duck-typed allocator needs nothing


def test_a_reset_option_of_the_wrong_type_is_refused():
    env = mrta_env.parallel_env(num_robots=2, tasks=TASK)
    with pytest.raises(ValueError, match="auto_retire must be True, False or None"):
        env.reset(seed=0, options={"auto_retire": "no"})
    with pytest.warns(UserWarning, match=r"reset ignores the option\(s\) \['auto_retier'\]"):
        env.reset(seed=0, options={"auto_retier": False})


def test_world_without_auto_retire_keeps_useless_robots():
    env = mrta_env.parallel_env(num_robots=2, tasks=TASK, start_poses=POSES,
                                auto_retire=False)
    obs, infos = env.reset(seed=0)
    obs, *_ = env.step({"corobot_0": 1})
    while not obs["corobot_1"]["action_mask"][1]:
        obs, *_ = env.step({})
    assert env.world.status[0] == mrta_env.Status.FREE  # inspected, useless, still in play
    env.step({"corobot_1": 1})
    while env.agents:
        env.step({})
    m = env.metrics()
    assert m["robots"][0]["sim_time"] == m["completion_time"]


@pytest.mark.parametrize("name", ["greedy[retire=never]", "spatial_queue[retire=at_start]"])
def test_unknown_retire_is_an_error_naming_it(name):
    with pytest.raises(ValueError, match=r"unknown retire '\w+' for \w+; expected one of "
                                         "when_useless, at_end"):
        policies.make_allocator(name)


def test_auto_retire_must_be_a_bool():
    with pytest.raises(ConfigError, match="auto_retire must be True or False, got 'no'"):
        mrta_env.parallel_env(num_robots=2, tasks=TASK, auto_retire="no")
