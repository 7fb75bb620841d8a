"""RLlib (new API stack) with the env: a PPO RLModule that honours the action mask, and the
env wrapped for RLlib.

Needs the ``rllib`` extra (``ray[rllib]`` 2.61, which pins gymnasium 1.2.2: install it in a
venv of its own, torch 2.13.0 first). Nothing else in mrta imports this module.

>>> from ray.rllib.algorithms.ppo import PPOConfig  # doctest: +SKIP
>>> from ray.rllib.core.rl_module.rl_module import RLModuleSpec  # doctest: +SKIP
>>> from ray.tune.registry import register_env  # doctest: +SKIP
>>> from train.rllib import MaskedPPOTorchRLModule, make_rllib_env  # doctest: +SKIP
>>> register_env("mrta", make_rllib_env)  # doctest: +SKIP

The observation of every agent is the env's ``Dict(observation=Box, action_mask=Box)``; the
module builds its networks on the ``observation`` part and adds ``log(mask)`` (a very large
negative number where the mask is 0) to the action logits, so masked actions are never
sampled, in exploration, inference and the training forward pass alike.
"""

from __future__ import annotations

from typing import Any

import gymnasium
from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import DefaultPPOTorchRLModule
from ray.rllib.core.columns import Columns
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.rllib.utils.torch_utils import FLOAT_MIN

import mrta_env

__all__ = ["MaskedPPOTorchRLModule", "make_rllib_env"]

OBS, MASK = "observation", "action_mask"


def make_rllib_env(config: dict[str, Any] | None = None) -> ParallelPettingZooEnv:
    """The env for RLlib: ``config`` holds env keys (RLlib's ``env_config``); the defaults
    are the count-independent features with slot actions and numeric infos."""
    keys = {"observation": "features", "infos": "numeric", **dict(config or {})}
    return ParallelPettingZooEnv(mrta_env.parallel_env(**keys))


class MaskedPPOTorchRLModule(DefaultPPOTorchRLModule):
    """PPO's default torch module over the ``observation`` entry of a Dict observation,
    with the ``action_mask`` entry applied to the action logits."""

    def __init__(self, *args: Any, observation_space: gymnasium.spaces.Dict | None = None,
                 **kwargs: Any) -> None:
        if not isinstance(observation_space, gymnasium.spaces.Dict) or \
                {OBS, MASK} - set(observation_space.spaces):
            raise ValueError(f"MaskedPPOTorchRLModule needs a Dict observation space with "
                             f"{OBS!r} and {MASK!r}, got {observation_space}")
        self._dict_space = observation_space
        super().__init__(*args, observation_space=observation_space[OBS], **kwargs)

    def setup(self) -> None:
        super().setup()  # the networks are built for the observation vector alone
        self.observation_space = self._dict_space

    @staticmethod
    def _split(batch: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        """The mask and the batch with its observations reduced to the vector."""
        obs = batch[Columns.OBS]
        if not isinstance(obs, dict):
            return batch.get(MASK), batch
        return obs[MASK], {**batch, Columns.OBS: obs[OBS], MASK: obs[MASK]}

    @staticmethod
    def _masked(out: dict[str, Any], mask: Any) -> dict[str, Any]:
        logits = out[Columns.ACTION_DIST_INPUTS]
        out[Columns.ACTION_DIST_INPUTS] = logits.masked_fill(mask <= 0, FLOAT_MIN)
        return out

    def _forward(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        mask, batch = self._split(batch)
        return self._masked(super()._forward(batch, **kwargs), mask)

    def _forward_train(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        mask, batch = self._split(batch)
        return self._masked(super()._forward_train(batch, **kwargs), mask)

    def compute_values(self, batch: dict[str, Any], embeddings: Any = None) -> Any:
        _, batch = self._split(batch)
        return super().compute_values(batch, embeddings)
