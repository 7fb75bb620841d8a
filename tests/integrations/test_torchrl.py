"""TorchRL's PettingZooWrapper (extra [torchrl]): specs, a masked policy rollout, the state."""

from __future__ import annotations

import pytest

pytest.importorskip("torchrl")

import torch  # noqa: E402
from torchrl.envs.libs.pettingzoo import PettingZooWrapper  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

import mrta_env  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:PettingZoo in TorchRL is tested")


def test_readme_example_masked_rollout(run_example):
    ns = run_example("torchrl")
    rollout, env = ns["rollout"], ns["env"]
    steps = rollout.batch_size[0]
    assert 5 < steps < 500 and rollout["next", "done"][-1].item()  # ran to the episode end
    actions, masks = rollout["corobot", "action"], rollout["corobot", "action_mask"]
    assert actions.shape == (steps, 5) and masks.shape == (steps, 5, 7)
    assert masks.gather(-1, actions.unsqueeze(-1)).all()  # every action was allowed
    assert (actions > 0).any() and not masks[1:].all()  # claims, and masks that bite
    assert rollout["state"].shape == (steps, 5 * 82)
    info = rollout["next", "corobot", "info"]
    assert info["reward_terms"].shape == (steps, 5, 4) and info["pose"].shape == (steps, 5, 3)
    assert env.observation_spec["corobot", "info", "slots"].shape == (5, 6)


def test_flat_observations_pass_the_spec_check_too():
    env = PettingZooWrapper(env=mrta_env.parallel_env(
        num_robots=5, task_file=mrta_env.worlds.path("t06_w00"), infos="numeric",
        agent_set="constant"), use_mask=True, categorical_actions=True, return_state=True,
        seed=1)
    check_env_specs(env)
    rollout = env.rollout(5)  # random actions inside the masks
    assert rollout["corobot", "observation", "observation"].shape[-1] == \
        env.observation_spec["corobot", "observation", "observation"].shape[-1]
    assert torch.isfinite(rollout["next", "corobot", "reward"]).all()
