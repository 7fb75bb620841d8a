"""The single-robot view registered with Gymnasium (core install only)."""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import numpy as np
import pytest

import mrta_env
from mrta_env.api.single import ENV_ID, SingleRobotEnv


def test_readme_example_passes_check_env_and_finishes(run_example):
    ns = run_example("gymnasium")
    assert ns["terminated"] and not ns["truncated"]
    assert ns["info"]["metrics"]["all_tasks_complete"]
    assert ns["info"]["metrics"]["robots"] == 1 and ns["info"]["metrics"]["tasks"] in (6, 12)


def test_spaces_masks_and_masked_actions():
    env = gymnasium.make(ENV_ID, task_counts=(6,), features={"k_tasks": 3, "k_mates": 1},
                         decision_mode="fixed", fixed_period=0.5)
    obs, info = env.reset(seed=1)
    assert env.observation_space.shape == (10 + 9 * 3 + 6,) and env.action_space.n == 4
    assert env.observation_space.contains(obs) and info["action_mask"].dtype == np.int8
    np.testing.assert_array_equal(env.unwrapped.action_masks(), info["action_mask"] == 1)
    obs, _, _, _, info = env.step(1)  # claims the nearest task
    assert info["action_mask"].tolist() == [1, 0, 0, 0]  # busy: only waiting is valid
    obs2, *_ = env.step(3)  # masked: counts as "no new assignment" (invalid="wait")
    strict = SingleRobotEnv(task_counts=(6,), invalid="raise", decision_mode="fixed")
    strict.reset(seed=1)
    strict.step(1)
    with pytest.raises(ValueError, match="masked slot action"):
        strict.step(3)


def test_same_seed_same_world_and_rollout():
    def trace(seed):
        env = SingleRobotEnv(task_counts=(6, 12))
        obs, info = env.reset(seed=seed)
        out = [obs]
        for _ in range(5):
            obs, *_ = env.step(int(np.flatnonzero(info["action_mask"])[-1]))
            out.append(obs)
        return np.stack(out)

    np.testing.assert_array_equal(trace(4), trace(4))
    assert not np.array_equal(trace(4), trace(5))


def test_import_registers_only_the_env_and_loads_no_extras():
    code = ("import sys, gymnasium; before = set(gymnasium.registry); import mrta_env; "
            "print(sorted(set(gymnasium.registry) - before)); "
            "print([m for m in ('pygame', 'torch', 'stable_baselines3', 'ray') "
            "if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out == [f"['{ENV_ID}']", "[]"]
    mrta_env.api.single.register()  # a second registration is a no-op
    assert gymnasium.spec(ENV_ID).entry_point == "mrta_env.api.single:SingleRobotEnv"


def test_rgb_frames():
    env = gymnasium.make(ENV_ID, task_counts=(6,), render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
