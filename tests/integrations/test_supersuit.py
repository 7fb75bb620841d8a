"""SuperSuit's vector env of the constant agent set with SB3 PPO (extra [supersuit])."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("supersuit")
pytest.importorskip("stable_baselines3")


def test_readme_example_trains_and_episodes_reset(run_example):
    ns = run_example("supersuit")
    model, venv = ns["model"], ns["venv"]
    assert model.num_timesteps >= 320 and venv.num_envs == 10
    obs = venv.reset()
    assert obs["observation"].shape == (10, 82) and obs["action_mask"].shape == (10, 7)
    ends = 0
    for _ in range(200):  # the policy's actions until both copies finished an episode
        actions, _ = model.predict(obs, deterministic=False)
        obs, rewards, dones, infos = venv.step(actions)
        assert rewards.shape == (10,) and np.isfinite(rewards).all()
        if dones.any():
            assert dones.reshape(2, 5).all(axis=1)[dones.reshape(2, 5).any(axis=1)].all()
            assert all("terminal_observation" in infos[i] for i in np.flatnonzero(dones))
            ends += int(dones.reshape(2, 5).any(axis=1).sum())
        if ends >= 2:
            break
    assert ends >= 2
