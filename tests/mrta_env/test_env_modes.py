"""The env's modes for other libraries: state_space, numeric infos and board_view, the
features observation with slot actions, the constant agent set; and that envs are freed."""

from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import mrta_env
from mrta_env.api.features import FeatureBuilder
from mrta_env.api.infos import REWARD_TERMS

# a robot that inspects task 0 and then has nothing it may do retires early
RETIRE_TASKS = [{"x": 0.0, "y": -4.0, "inspections": 3}, {"x": 3.0, "y": 3.0, "inspections": 1}]


def _env(world_file, **kw):
    return mrta_env.parallel_env(num_robots=5, task_file=str(world_file), **kw)


def _valid(obs, agents, rng):
    return {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in agents}


def _until_someone_retires(env, seed=0):
    """Step with random valid actions until a robot is out of play while others work."""
    obs, infos = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    while env.agents:
        obs, rew, term, trunc, infos = env.step(_valid(obs, env.agents, rng))
        out = [a for a in env.possible_agents if a in infos and not infos[a]["in_play"]]
        if out and env.agents:
            return obs, rew, term, trunc, infos, out
    raise AssertionError("no robot retired before the end")


# ----------------------------------------------------------------- state
@pytest.mark.parametrize("observation", ["full", "own", "features"])
def test_state_lies_in_state_space_all_episode(observation):
    env = mrta_env.parallel_env(num_robots=3, tasks=RETIRE_TASKS, observation=observation)
    obs, _ = env.reset(seed=1)
    d = env.observation_space("corobot_0")["observation"].shape[0]
    assert env.state_space.shape == (3 * d,) and env.state_space is env.state_space
    rng = np.random.default_rng(1)
    retired_seen = False
    while env.agents:
        state = env.state()
        assert state.dtype == np.float32 and env.state_space.contains(state)
        for a, o in obs.items():  # the state is the observations, in index order
            i = env.agent_index[a]
            np.testing.assert_array_equal(state[i * d:(i + 1) * d], o["observation"])
        if len(env.agents) < 3:
            retired_seen = True
            gone = [env.agent_index[a] for a in env.possible_agents if a not in env.agents]
            assert all(not state[i * d:(i + 1) * d].any() for i in gone)
        obs, *_ = env.step(_valid(obs, env.agents, rng))
    assert retired_seen


def test_state_before_reset_raises(world_file):
    with pytest.raises(RuntimeError, match="reset"):
        _env(world_file).state()


# ----------------------------------------------------------------- infos
def _numeric(value):
    arr = np.asarray(value)
    return arr.dtype.kind in "biuf" and arr.dtype != object


def test_numeric_infos_hold_fixed_shape_numbers_only(world_file):
    env = _env(world_file, infos="numeric", observation="features")
    obs, infos = env.reset(seed=0)
    shapes = {k: np.shape(v) for k, v in infos["corobot_0"].items()}
    assert set(shapes) == {"pose", "status", "task", "in_play", "time", "reward_terms",
                           "invalid_action", "claim_lost", "slots"}
    assert shapes["reward_terms"] == (len(REWARD_TERMS),) and shapes["slots"] == (6,)
    rng = np.random.default_rng(0)
    while env.agents:
        for info in infos.values():
            assert {k: np.shape(v) for k, v in info.items()} == shapes
            assert all(_numeric(v) for v in info.values())
        obs, _, _, _, infos = env.step(_valid(obs, env.agents, rng))
    assert any(info["reward_terms"][REWARD_TERMS.index("completion")] for info in
               infos.values())


def test_board_view_matches_the_full_infos_board(world_file):
    full, numeric = _env(world_file), _env(world_file, infos="numeric")
    (o1, i1), (o2, i2) = full.reset(seed=4), numeric.reset(seed=4)
    for _ in range(3):
        assert "board" not in i2["corobot_0"]
        for a in full.agents:
            assert numeric.board_view(a) == i1[a]["board"]
            assert i2[a]["status"] == int(i1[a]["board"].status[full.agent_index[a]])
        actions = _valid(o1, full.agents, np.random.default_rng(0))
        o1, *_, i1 = full.step(actions)
        o2, *_, i2 = numeric.step(actions)
    with pytest.raises(KeyError, match="unknown agent"):
        numeric.board_view("robot_9")


def test_board_view_before_reset_raises(world_file):
    with pytest.raises(RuntimeError, match="reset"):
        _env(world_file).board_view("corobot_0")


# ----------------------------------------------------------------- features
def test_features_mode_spaces_and_observations(world_file):
    env = _env(world_file, observation="features", features={"k_tasks": 4, "k_mates": 2})
    size = 10 + 9 * 4 + 6 * 2
    assert env.observation_space("corobot_0")["observation"].shape == (size,)
    assert env.observation_space("corobot_0")["action_mask"].shape == (5,)
    assert env.action_space("corobot_0").n == 5 and env.observation_layout["size"] == size
    obs, infos = env.reset(seed=0)
    # the same numbers as the FeatureBuilder on the board and the flat env's masks
    flat = _env(world_file)
    fobs, finfos = flat.reset(seed=0)
    masks = np.stack([fobs[a]["action_mask"] for a in flat.possible_agents])
    feats = FeatureBuilder(env.config.features).build(finfos["corobot_0"]["board"], masks,
                                                      np.ones(5, bool))
    for a, i in env.agent_index.items():
        np.testing.assert_array_equal(obs[a]["observation"], feats.obs[i])
        np.testing.assert_array_equal(obs[a]["action_mask"], feats.masks[i])
        np.testing.assert_array_equal(infos[a]["slots"], feats.slots[i])
        assert env.observation_space(a).contains(obs[a])


def test_slot_actions_claim_the_slots_task(world_file):
    env = _env(world_file, observation="features", decision_mode="fixed", fixed_period=0.1,
               invalid_action="raise")
    obs, infos = env.reset(seed=0)
    task = int(infos["corobot_2"]["slots"][1])
    _, _, _, _, infos = env.step({"corobot_2": 2})
    assert infos["corobot_2"]["task"] == task
    assert obs["corobot_2"]["action_mask"][2] == 1
    obs, _, _, _, infos = env.step({})
    assert obs["corobot_2"]["action_mask"].tolist() == [1, 0, 0, 0, 0, 0, 0]  # busy: waits
    with pytest.raises(ValueError, match=r"masked action 3 \(task slot 2.*corobot_2.*assigned"):
        env.step({"corobot_2": 3})


def test_features_mode_rejects_wheels():
    with pytest.raises(mrta_env.ConfigError, match="features"):
        mrta_env.parallel_env(num_robots=2, tasks=RETIRE_TASKS[1:], observation="features",
                              action_mode="wheels")


# ----------------------------------------------------------------- constant agent set
def test_constant_agent_set_keeps_retired_robots_until_the_end():
    env = mrta_env.parallel_env(num_robots=3, tasks=RETIRE_TASKS, agent_set="constant",
                                infos="numeric", invalid_action="raise")
    obs, _, _, _, infos, out = _until_someone_retires(env)
    weights = env.config.rewards.as_dict()
    rng = np.random.default_rng(3)
    steps = 0
    while env.agents:
        assert env.agents == env.possible_agents
        out = {a for a, info in infos.items() if not info["in_play"]}
        for a in out:  # zero observation, only "no new assignment"
            assert not obs[a]["observation"].any()
            assert obs[a]["action_mask"].tolist() == [1, 0, 0]
        with pytest.raises(ValueError, match="the robot is retired"):
            env.step({sorted(out)[0]: 1})
        obs, rew, term, trunc, infos = env.step(_valid(obs, env.agents, rng))
        team = sum(weights[t] * c for t, c in zip(REWARD_TERMS, infos["corobot_0"][
            "reward_terms"]))
        for a in env.possible_agents:  # no reward once out, the team reward for the others
            assert rew[a] == (0.0 if a in out else pytest.approx(team))
            assert term[a] == (not env.agents) and not trunc[a]
        steps += 1
    assert steps >= 2 and env.metrics()["all_tasks_complete"]


def test_shrinking_agent_set_lets_retired_robots_leave():
    env = mrta_env.parallel_env(num_robots=3, tasks=RETIRE_TASKS)
    obs, rew, term, trunc, infos, out = _until_someone_retires(env)
    assert all(term[a] for a in out) and not set(out) & set(env.agents)


@pytest.mark.parametrize("kw", [{"agent_set": "constant", "infos": "numeric"},
                                {"observation": "features", "agent_set": "constant"}])
def test_parallel_api_in_the_other_modes(world_file, kw):
    parallel_api_test(_env(world_file, **kw), num_cycles=60)


# ----------------------------------------------------------------- memory
def test_envs_are_freed_space_caches_included(world_file):
    refs = []
    for _ in range(300):
        env = mrta_env.parallel_env(num_robots=2, tasks=RETIRE_TASKS[1:])
        env.observation_space("corobot_0")
        env.action_space("corobot_1")
        assert env.state_space.shape == (2 * 31,)  # 18 own + 9 task + 4 mate each
        refs.append(weakref.ref(env))
    del env
    gc.collect()
    assert sum(r() is not None for r in refs) == 0


@pytest.mark.parametrize("bad, names", [({"infos": "text"}, "infos"),
                                        ({"agent_set": "fixed"}, "agent_set"),
                                        ({"observation": "pixels"}, "observation"),
                                        ({"features": {"k_tasks": 0}}, "k_tasks"),
                                        ({"features": {"slots": 3}}, "'slots'")])
def test_bad_mode_keys_are_refused_by_name(bad, names):
    with pytest.raises(mrta_env.ConfigError, match=names):
        mrta_env.parallel_env(num_robots=2, tasks=RETIRE_TASKS[1:], **bad)
