"""RLlib's ParallelPettingZooEnv with the masking RLModule (extra [rllib], own venv: it pins
gymnasium 1.2.2). Slow; skipped where ``ray.rllib`` is not importable (``make test-rllib``
runs it)."""

from __future__ import annotations

import pytest

pytest.importorskip("ray.rllib")

import numpy as np  # noqa: E402
import torch  # noqa: E402

pytestmark = pytest.mark.slow


def test_readme_example_trains_with_masks(run_example):
    ns = run_example("rllib")
    assert ns["result"]["env_runners"]["num_env_steps_sampled_lifetime"] >= 400


def test_module_never_picks_a_masked_action():
    from ray.rllib.core.columns import Columns

    from train.rllib import MaskedPPOTorchRLModule, make_rllib_env

    env = make_rllib_env({"num_robots": 5, "task_file": __import__(
        "mrta_env").worlds.path("t06_w00")})
    space = env.observation_space["corobot_0"]
    module = MaskedPPOTorchRLModule(observation_space=space,
                                    action_space=env.action_space["corobot_0"],
                                    model_config={"fcnet_hiddens": [8]})
    obs = np.random.default_rng(0).uniform(-1, 1, (64, 82)).astype(np.float32)
    mask = np.zeros((64, 7), dtype=np.int8)
    mask[np.arange(64), np.random.default_rng(1).integers(0, 7, 64)] = 1
    batch = {Columns.OBS: {"observation": torch.as_tensor(obs),
                           "action_mask": torch.as_tensor(mask)}}
    logits = module.forward_inference(batch)[Columns.ACTION_DIST_INPUTS]
    np.testing.assert_array_equal(logits.argmax(-1).numpy(), mask.argmax(-1))
