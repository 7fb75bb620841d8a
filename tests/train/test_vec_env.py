"""The VecEnv contract of the adapter: shapes, masks, resets inside step, seeding."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import VecCheckNan, VecEnv, VecMonitor  # noqa: E402

from mrta_env.api.features import FeatureConfig  # noqa: E402
from train.vec_env import MRTAVecEnv, SingleRobotEnv, WorldSampler  # noqa: E402

SAMPLERS = (WorldSampler(2, (3,)), WorldSampler(3, (2, 4)))
FEATURES = FeatureConfig(k_tasks=3, k_mates=2)


def make(seed=1):
    venv = MRTAVecEnv(SAMPLERS, FEATURES)
    venv.seed(seed)
    return venv


def last_valid(masks):
    """A deterministic masked policy: the highest valid slot."""
    return np.array([np.flatnonzero(m)[-1] for m in masks])


def run(venv, steps, policy=last_valid):
    """Step ``steps`` times; returns every (obs, rewards, dones, infos)."""
    out = [(venv.reset(), None, None, None)]
    for _ in range(steps):
        masks = np.stack(venv.env_method("action_masks"))
        out.append(venv.step(policy(masks)))
    return out


def test_spaces_shapes_and_masks():
    venv = make()
    assert isinstance(venv, VecEnv) and venv.num_envs == 5  # one sub-env per robot
    obs = venv.reset()
    assert obs.shape == (5, FEATURES.size) and obs.dtype == np.float32
    assert venv.observation_space.shape == (FEATURES.size,)
    assert venv.action_space.n == FEATURES.n_actions
    assert venv.has_attr("action_masks")  # what MaskablePPO checks
    masks = np.stack(venv.env_method("action_masks"))
    assert masks.shape == (5, FEATURES.n_actions) and masks.dtype == bool
    assert masks[:, 0].all()  # "no new assignment" is always valid
    assert masks[:, 1:].any()  # at t = 0 free robots may claim
    single = venv.env_method("action_masks", indices=[3])
    assert len(single) == 1 and (single[0] == masks[3]).all()
    assert venv.get_attr("num_agents", indices=[0, 2]) == [2, 3]


def test_episode_ends_reset_inside_step_with_terminal_observation():
    venv = VecMonitor(make())
    seen = 0
    obs = venv.reset()
    for _ in range(400):
        masks = np.stack(venv.env_method("action_masks"))
        assert not masks[obs[:, 0] == 0.0, 1:].any()  # a robot that is not free may only wait
        obs, rewards, dones, infos = venv.step(last_valid(masks))
        assert obs.shape == (5, FEATURES.size) and rewards.shape == (5,)
        if dones.any():
            copies = [slice(0, 2), slice(2, 5)]
            for span in copies:
                d = dones[span]
                assert d.all() or not d.any()  # a copy's robots end together
            for i in np.flatnonzero(dones):
                term = infos[i]["terminal_observation"]
                assert term.shape == (FEATURES.size,)
                assert "episode" in infos[i]  # VecMonitor saw the episode
                assert infos[i]["TimeLimit.truncated"] is False
            first = [s.start for s in copies if dones[s].all()]
            assert all(infos[i]["metrics"]["all_tasks_complete"] for i in first)
            # the next observation is the start of a new episode: every robot free
            assert all(obs[i][0] == 1.0 for s in copies if dones[s].all()
                       for i in range(s.start, s.stop))
            seen += int(dones.sum())
        if seen >= 10:
            break
    assert seen >= 10


def test_same_seed_same_rollout_other_seed_other_worlds():
    a, b, c = run(make(5), 12), run(make(5), 12), run(make(6), 12)
    for x, y in zip(a, b):
        assert np.array_equal(x[0], y[0])
        if x[1] is not None:
            assert np.array_equal(x[1], y[1]) and np.array_equal(x[2], y[2])
    assert not all(np.array_equal(x[0], z[0]) for x, z in zip(a, c))


def test_seed_applies_at_the_next_reset_only():
    venv = make(5)
    first = venv.reset()
    venv.seed(5)
    assert np.array_equal(venv.reset(), first)
    assert all(s is None for s in venv._seeds)  # consumed, as in SB3's own VecEnvs


def test_masked_action_raises_and_nan_check_passes():
    venv = VecCheckNan(make(), raise_exception=True)
    venv.reset()
    masks = np.stack(venv.env_method("action_masks"))
    bad = np.zeros(5, dtype=int)
    bad[0] = int(np.flatnonzero(~masks[0])[0]) if (~masks[0]).any() else FEATURES.n_actions
    with pytest.raises(ValueError):
        venv.step(bad)


def test_single_robot_env_passes_sb3_check_env():
    env = SingleRobotEnv(sampler=WorldSampler(1, (2,)), features=FEATURES)
    check_env(env, warn=True)
    obs, _ = env.reset(seed=3)
    total, done = 0.0, False
    while not done:
        a = int(np.flatnonzero(env.action_masks())[-1])
        obs, r, term, trunc, info = env.step(a)
        total += r
        done = term or trunc
    assert term and info["metrics"]["all_tasks_complete"] and total < 0
