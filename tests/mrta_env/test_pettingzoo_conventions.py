"""The PettingZoo and Gymnasium conventions, on the default config: every PettingZoo test that
applies runs on ``mrta_env.parallel_env()`` / ``mrta_env.env()`` as a PettingZoo user would
call them (no argument, or only ``max_cycles``), plus what those tests do not check."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    performance_benchmark,
    render_test,
    seed_test,
)
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

import mrta_env
import policies
from mrta_env import ResetOptionWarning, mrta_v0
from mrta_env.api.single import ENV_ID, MAX_EPISODE_STEPS, SingleRobotVectorEnv

SHORT = 12  # decision steps: every test below stays short


def _only_reset_option_warnings(caught: list[warnings.WarningMessage]) -> None:
    """PettingZoo's API tests pass ``options={"options": 1}`` to reset, which the env warns
    about (on purpose: the env's docstring, Reset); nothing else may warn."""
    others = [f"{w.category.__name__}: {w.message}" for w in caught
              if not issubclass(w.category, ResetOptionWarning)]
    assert not others, others


# ----------------------------------------------------------------- the default world
def test_no_argument_gives_the_documented_default_world():
    env = mrta_env.parallel_env()
    assert env.possible_agents == [f"corobot_{i}" for i in range(5)]
    assert env.config.task_file == str(mrta_env.worlds.path(mrta_env.DEFAULT_WORLD))
    assert mrta_env.DEFAULT_WORLD == "t12_w00" and env.max_tasks == 12
    assert env.config.invalid_action == "ignore" and env.config.max_cycles is None
    assert "t12_w00" in mrta_env.MRTAParallelEnv.__doc__
    obs, infos = env.reset(seed=0)
    assert set(obs) == set(env.possible_agents)
    assert int(infos["corobot_0"]["board"].on_board.sum()) == 12


def test_poisson_arrivals_still_draw_their_own_tasks():
    env = mrta_env.parallel_env(arrivals={"mode": "poisson", "initial": 3, "max_tasks": 6})
    assert env.config.task_file is None and env.max_tasks == 6


# ----------------------------------------------------------------- PettingZoo's own tests
def test_aec_api_test():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(mrta_env.env(), num_cycles=SHORT)
    _only_reset_option_warnings(caught)
    assert any(issubclass(w.category, ResetOptionWarning) for w in caught)


def test_parallel_api_test():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(mrta_env.parallel_env(), num_cycles=SHORT)
    _only_reset_option_warnings(caught)


def test_seed_tests_sample_without_the_mask_and_pass():
    """Both seed tests draw ``action_space(agent).sample()`` (the parallel one without the
    mask): the default ``invalid_action="ignore"`` drops masked claims instead of raising."""
    seed_test(mrta_env.env, num_cycles=4)  # at most num_cycles x 5 robots turns or steps
    parallel_seed_test(mrta_env.parallel_env, num_cycles=4)


def test_max_cycles_test_on_the_versioned_module():
    max_cycles_test(mrta_v0)


def test_render_test():
    render_test(mrta_env.env)


def test_performance_benchmark(capsys):
    performance_benchmark(mrta_env.env(max_cycles=SHORT))
    out = capsys.readouterr().out
    assert "Finished performance benchmark" in out
    assert float(out.split(" turns per second")[0].split()[-1]) > 0


# ----------------------------------------------------------------- names and forms
def test_versioned_alias_raw_env_and_name():
    assert mrta_v0.__name__ == "mrta_env.mrta_v0"
    for make in (mrta_v0.env, mrta_v0.parallel_env, mrta_v0.raw_env):
        assert make().metadata["name"] == "mrta_v0"
    raw, aec = mrta_env.raw_env(), mrta_env.env()
    assert isinstance(raw, parallel_to_aec_wrapper) and not isinstance(raw, OrderEnforcingWrapper)
    assert isinstance(aec, OrderEnforcingWrapper) and isinstance(aec.env, parallel_to_aec_wrapper)
    assert mrta_env.parallel_env is mrta_v0.parallel_env


# ----------------------------------------------------------------- max_cycles
def test_max_cycles_truncates_every_agent_after_that_many_steps():
    env = mrta_env.parallel_env(max_cycles=3)
    env.reset(seed=0)
    for step in range(1, 4):
        _, _, term, trunc, _ = env.step({})
        assert not any(term.values())
        assert all(trunc.values()) == (step == 3)
    assert env.agents == []
    m = env.metrics()
    assert m["truncated"] and not m["all_tasks_complete"] and m["time"] < env.config.max_time
    env.max_cycles = 5  # settable between episodes, as PettingZoo's API test does
    env.reset(seed=0)
    steps = 0
    while env.agents:
        env.step({})
        steps += 1
    assert steps == 5


def test_max_cycles_counts_cycles_in_the_aec_form():
    aec = mrta_env.env(max_cycles=2)
    aec.reset(seed=0)
    turns = 0
    for agent in aec.agent_iter():
        done = aec.terminations[agent] or aec.truncations[agent]
        aec.step(None if done else 0)
        turns += 1
    assert turns == 5 * (2 + 1)  # each robot: two cycles, then its dead step


@pytest.mark.parametrize("bad", [0, -1, True, 2.5])
def test_max_cycles_must_be_a_whole_number_of_steps(bad):
    with pytest.raises(mrta_env.ConfigError, match="max_cycles"):
        mrta_env.parallel_env(max_cycles=bad)


# ----------------------------------------------------------------- masked actions
def _held(env):
    """A step in which corobot_0 holds task 0 (claimable for nobody else)."""
    env.reset(seed=0)
    env.step({"corobot_0": 1})
    return env


def test_a_masked_claim_is_dropped_counted_and_penalised_by_default():
    env = _held(mrta_env.parallel_env(decision_mode="fixed", fixed_period=0.1))
    _, rew, _, _, infos = env.step({"corobot_1": 1})
    assert infos["corobot_1"]["invalid_action"] == 1 and infos["corobot_1"]["task"] == -1
    assert infos["corobot_1"]["reward_terms"]["invalid"] == 1
    clean = _held(mrta_env.parallel_env(decision_mode="fixed", fixed_period=0.1))
    _, base, _, _, _ = clean.step({})
    assert rew["corobot_1"] == pytest.approx(base["corobot_1"] - 1.0)  # rewards.invalid = -1


def test_raise_stays_available_and_the_allocators_envs_use_it():
    env = _held(mrta_env.parallel_env(decision_mode="fixed", fixed_period=0.1,
                                      invalid_action="raise"))
    with pytest.raises(ValueError, match=r"masked action 1 .*corobot_1"):
        env.step({"corobot_1": 1})
    for name in ("greedy", "spatial_queue"):
        built = policies.make_env(policies.make_allocator(name))
        assert built.config.invalid_action == "raise"
    assert policies.make_env(policies.make_allocator("greedy"),
                             invalid_action="ignore").config.invalid_action == "ignore"


# ----------------------------------------------------------------- reset options
def test_unknown_reset_options_warn_and_known_ones_do_not():
    env = mrta_env.parallel_env()
    with pytest.warns(ResetOptionWarning, match=r"\['auto_retier'\].*auto_retire"):
        env.reset(seed=0, options={"auto_retier": False})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.reset(seed=0, options={"auto_retire": False})
    assert env.world.auto_retire is False


# ----------------------------------------------------------------- Gymnasium
def test_the_gymnasium_registration_declares_steps_and_a_vector_entry_point():
    spec = gymnasium.spec(ENV_ID)
    assert spec.max_episode_steps == MAX_EPISODE_STEPS == 500
    assert spec.vector_entry_point == "mrta_env.api.single:make_vector"
    env = gymnasium.make(ENV_ID, task_counts=(6,), max_episode_steps=3)
    env.reset(seed=0)
    ends = [env.step(0)[2:4] for _ in range(3)]
    assert ends == [(False, False), (False, False), (False, True)]  # TimeLimit at 3 steps


def test_make_vec_uses_the_vector_entry_point():
    venv = gymnasium.make_vec(ENV_ID, num_envs=3, task_counts=(6,))
    assert isinstance(venv, SingleRobotVectorEnv)
    obs, info = venv.reset(seed=0)
    assert obs.shape == (3, 82) and venv.action_masks().shape == (3, 7)
    assert (venv.action_masks() == info["action_mask"].astype(bool)).all()
    masks = venv.action_masks()
    actions = np.array([int(m[1:].argmax()) + 1 if m[1:].any() else 0 for m in masks])
    obs, reward, term, trunc, info = venv.step(actions)
    assert obs.shape == (3, 82) and reward.shape == (3,)
    venv.close()
    with pytest.raises(ValueError, match="num_envs"):
        gymnasium.make_vec(ENV_ID, num_envs=0)
