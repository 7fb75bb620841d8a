"""A stable-baselines3 ``VecEnv`` over :class:`mrta_env.MRTAParallelEnv`: one sub-env per robot.

Every robot of every env copy is one sub-env (index ``offset[copy] + robot``), so one shared
policy acts for all robots. Each copy is a :class:`mrta_env.api.sampler.TeamRunner`: it keeps
its team size for its lifetime and draws a fresh world (task count and positions) at every
episode from its :class:`WorldSampler`. Action masks reach ``MaskablePPO`` through
``env_method("action_masks")`` (cached at every step); seeds come through SB3's
``VecEnv.seed`` (``_seeds``), consumed at the next ``reset``; a copy whose episode ends is
reset inside ``step_wait`` and the last observation of each of its robots is kept in
``infos[i]["terminal_observation"]``.

Observations and actions are the env's own ``observation="features"`` mode (the
count-independent vector of :mod:`mrta_env.api.features` and a slot action: 0 = no new
assignment, j = claim the task in slot j - 1) with ``agent_set="constant"``: a robot that
retired stays a zero observation whose only valid action is 0, with reward 0, until its
copy's episode ends.

Reward: the env's own team reward (named terms times weights, ``rewards=`` in the env
kwargs), the same for every robot in play. See :data:`DEFAULT_REWARDS` for the weights used
in training and why.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from mrta_env.api import sampler as _sampler
from mrta_env.api.features import CLIP, FeatureConfig
from mrta_env.api.sampler import TeamRunner
from mrta_env.api.single import SingleRobotEnv

__all__ = ["DEFAULT_REWARDS", "MRTAVecEnv", "SingleRobotEnv", "SubEnvVec", "TeamRunner",
           "WorldSampler", "make_samplers", "spaces_for"]

# Team reward weights for training: the completion time is what counts, so the main term is
# -0.01 per simulated second while work remains (an episode of 120 s returns about -1.2);
# a small bonus per inspection (shaping: the total over an episode is fixed by the world, so
# it only rewards doing inspections sooner) gives a denser signal than the time alone.
DEFAULT_REWARDS: dict[str, float] = {"time": -0.01, "inspection": 0.01, "completion": 0.0}
TRAIN_MAX_TIME = 900.0  # s: training episodes stop here (a jammed team does not stall a run)


@dataclass(frozen=True)
class WorldSampler(_sampler.WorldSampler):
    """:class:`mrta_env.api.sampler.WorldSampler` with the training defaults under the
    ``env_kwargs``: episodes stop at :data:`TRAIN_MAX_TIME` and reward with
    :data:`DEFAULT_REWARDS`."""

    defaults: ClassVar[Mapping[str, Any]] = {"max_time": TRAIN_MAX_TIME,
                                             "rewards": DEFAULT_REWARDS}


def spaces_for(config: FeatureConfig) -> tuple[gymnasium.spaces.Box, gymnasium.spaces.Discrete]:
    """Observation and action spaces of one robot."""
    obs = gymnasium.spaces.Box(-CLIP, CLIP, (config.size,), dtype=np.float32)
    return obs, gymnasium.spaces.Discrete(config.n_actions)


class SubEnvVec(VecEnv):
    """The SB3 ``VecEnv`` plumbing shared by the vector envs of :mod:`train`: every robot of
    every env copy is one sub-env (index ``offsets[copy] + robot``); a subclass sets
    :attr:`offsets` ((copies + 1,) int: each copy's first sub-env, then the number of
    sub-envs) and :attr:`_masks`
    ((num_envs, n_actions) bool) and says where copy ``c``'s env is (:meth:`_env_at`)."""

    offsets: np.ndarray
    _masks: np.ndarray

    def _env_at(self, c: int) -> Any:
        """Copy ``c``'s env (None before it is built)."""
        raise NotImplementedError

    def _copies(self) -> int:
        return len(self.offsets) - 1

    def close(self) -> None:
        for c in range(self._copies()):
            env = self._env_at(c)
            if env is not None:
                env.close()

    def _copy_of(self, i: int) -> int:
        return int(np.searchsorted(self.offsets, i, side="right") - 1)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        idx = list(self._get_indices(indices))
        if attr_name == "action_masks":
            return [lambda i=i: self._masks[i].copy() for i in idx]
        if attr_name == "render_mode":
            return [None] * len(idx)
        return [getattr(self._env_at(self._copy_of(i)), attr_name) for i in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for c in sorted({self._copy_of(i) for i in self._get_indices(indices)}):
            setattr(self._env_at(c), attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        idx = list(self._get_indices(indices))
        if method_name == "action_masks":
            return [self._masks[i].copy() for i in idx]
        return [getattr(self._env_at(self._copy_of(i)), method_name)(
            *method_args, **method_kwargs) for i in idx]

    def env_is_wrapped(self, wrapper_class: type[gymnasium.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))


class MRTAVecEnv(SubEnvVec):
    """One sub-env per robot of every copy; ``samplers`` gives each copy's team and worlds.

    ``infos[i]`` of the first robot of a copy whose episode ended also carries ``metrics``
    (the env's completion time, team size and task count of that episode).
    """

    render_mode = None

    def __init__(self, samplers: Sequence[WorldSampler],
                 features: FeatureConfig | None = None) -> None:
        self.feature_config = features or FeatureConfig()
        self.runners = [TeamRunner(s, self.feature_config) for s in samplers]
        sizes = [r.m for r in self.runners]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        obs_space, act_space = spaces_for(self.feature_config)
        super().__init__(int(self.offsets[-1]), obs_space, act_space)
        self._obs = np.zeros((self.num_envs, self.feature_config.size), dtype=np.float32)
        self._masks = np.ones((self.num_envs, self.feature_config.n_actions), dtype=bool)
        self._actions: np.ndarray | None = None

    def _span(self, c: int) -> slice:
        return slice(int(self.offsets[c]), int(self.offsets[c + 1]))

    def _store(self, c: int, obs: np.ndarray) -> None:
        self._obs[self._span(c)] = obs
        self._masks[self._span(c)] = self.runners[c].masks

    def reset(self) -> np.ndarray:
        for c, runner in enumerate(self.runners):
            seed = self._seeds[int(self.offsets[c])]
            if seed is not None:
                runner.seed(seed)
            self._store(c, runner.reset())
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for c, runner in enumerate(self.runners):
            span = self._span(c)
            obs, r, done, truncated = runner.step(self._actions[span])
            rewards[span] = r
            if done:
                dones[span] = True
                for k, i in enumerate(range(span.start, span.stop)):
                    infos[i] = {"terminal_observation": obs[k].copy(),
                                "TimeLimit.truncated": truncated}
                infos[span.start]["metrics"] = runner.summary()
                obs = runner.reset()
            self._store(c, obs)
        self._actions = None
        return self._obs.copy(), rewards, dones, infos

    def action_masks(self) -> np.ndarray:
        """(num_envs, n_actions) bool masks of the current observations."""
        return self._masks.copy()

    def _env_at(self, c: int) -> Any:
        return self.runners[c].env


def make_samplers(robots: Sequence[int], tasks: Sequence[int], worlds_dir: str | Path | None,
                  copies: int = 1, env_kwargs: Mapping[str, Any] | None = None
                  ) -> list[WorldSampler]:
    """One sampler per team size in ``robots`` (``copies`` of each), every one drawing
    ``tasks`` counts."""
    wd = None if worlds_dir is None else str(worlds_dir)
    return [WorldSampler(int(m), tuple(int(n) for n in tasks), wd, dict(env_kwargs or {}))
            for m in robots for _ in range(copies)]
