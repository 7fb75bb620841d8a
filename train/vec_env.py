"""A stable-baselines3 ``VecEnv`` over :class:`mrta_env.MRTAParallelEnv`: one sub-env per robot.

Every robot of every env copy is one sub-env (index ``offset[copy] + robot``), so one shared
policy acts for all robots. Each copy keeps its team size for its lifetime and draws a fresh
world (task count and positions) at every episode from its :class:`WorldSampler`. Action
masks reach ``MaskablePPO`` through ``env_method("action_masks")`` (cached at every step);
seeds come through SB3's ``VecEnv.seed`` (``_seeds``), consumed at the next ``reset``; a copy
whose episode ends is reset inside ``step_wait`` and the last observation of each of its
robots is kept in ``infos[i]["terminal_observation"]``.

Observations and actions are those of :mod:`mrta_env.api.features`: a fixed-size vector per robot
and a slot action (0 = no new assignment, j = claim the task in slot j - 1). A robot that
retired (left ``env.agents``) stays a zero observation whose only valid action is 0, with
reward 0, until its copy's episode ends.

Reward: the env's own team reward (named terms times weights, ``rewards=`` in the env
kwargs), the same for every robot in play. See :data:`DEFAULT_REWARDS` for the weights used
in training and why.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

import mrta_env
from mrta_env.api.features import CLIP, FeatureBuilder, FeatureConfig, Features, observe
from mrta_env.sim.placement import sample_tasks

__all__ = ["DEFAULT_REWARDS", "MRTAVecEnv", "SingleRobotEnv", "TeamRunner", "WorldSampler",
           "make_samplers", "spaces_for"]

# Team reward weights for training: the completion time is what counts, so the main term is
# -0.01 per simulated second while work remains (an episode of 120 s returns about -1.2);
# a small bonus per inspection (shaping: the total over an episode is fixed by the world, so
# it only rewards doing inspections sooner) gives a denser signal than the time alone.
DEFAULT_REWARDS: dict[str, float] = {"time": -0.01, "inspection": 0.01, "completion": 0.0}
TRAIN_MAX_TIME = 900.0  # s: training episodes stop here (a jammed team does not stall a run)


@dataclass(frozen=True)
class WorldSampler:
    """Draws one episode's env for a team of ``num_robots``: ``task_counts`` tasks (one drawn
    uniformly per episode) placed by the thesis's rules with ``inspections`` (low, high) each
    (capped at the team size: every inspection needs a distinct robot), or a task file of that
    count from ``worlds_dir``. ``env_kwargs`` go to :func:`mrta_env.parallel_env`."""

    num_robots: int
    task_counts: tuple[int, ...] = (6, 12, 18, 24)
    worlds_dir: str | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    inspections: tuple[int, int] = (3, 5)

    def __post_init__(self) -> None:
        if self.num_robots < 1 or not self.task_counts or min(self.task_counts) < 1:
            raise ValueError(f"bad world sampler {self}")
        if self.worlds_dir is not None:
            from mrta_env.worlds import find_worlds

            found = find_worlds(self.worlds_dir, self.task_counts)
            object.__setattr__(self, "_files", {n: [str(p) for p in v] for n, v in found.items()})

    def make(self, rng: np.random.Generator) -> mrta_env.MRTAParallelEnv:
        """A new env with a world drawn from ``rng``."""
        n = int(rng.choice(self.task_counts))
        kwargs: dict[str, Any] = {"max_time": TRAIN_MAX_TIME, "rewards": DEFAULT_REWARDS,
                                  **self.env_kwargs, "num_robots": self.num_robots}
        if self.worlds_dir is not None:
            files = self._files[n]  # type: ignore[attr-defined]
            kwargs["task_file"] = files[int(rng.integers(len(files)))]
        else:
            lo, hi = (min(k, self.num_robots) for k in self.inspections)
            kwargs["tasks"] = sample_tasks(rng, n, inspections_range=(lo, hi))
        return mrta_env.parallel_env(**kwargs)


class TeamRunner:
    """One env copy: draws worlds, builds features, maps slot actions to env actions and
    resets itself when an episode ends. Arrays are (num_robots, ...)."""

    def __init__(self, sampler: WorldSampler, builder: FeatureBuilder,
                 invalid: str = "raise") -> None:
        if invalid not in ("raise", "wait"):
            raise ValueError(f"invalid must be 'raise' or 'wait', got {invalid!r}")
        self.invalid = invalid
        self.sampler = sampler
        self.builder = builder
        self.m = sampler.num_robots
        self.rng = np.random.default_rng()
        self.env: mrta_env.MRTAParallelEnv | None = None
        self.features: Features | None = None
        self.episode_steps = 0

    def seed(self, seed: int | None) -> None:
        """Restart the copy's world and episode stream from ``seed``."""
        self.rng = np.random.default_rng(seed)

    def reset(self) -> np.ndarray:
        """Start an episode in a new world; returns the observations (m, size)."""
        if self.env is not None:
            self.env.close()
        self.env = self.sampler.make(self.rng)
        obs, infos = self.env.reset(seed=int(self.rng.integers(2**31 - 1)))
        self.episode_steps = 0
        return self._observe(obs, infos)

    def _observe(self, obs: Mapping[str, Any], infos: Mapping[str, Any],
                 in_play: Sequence[str] | None = None) -> np.ndarray:
        env = self.env
        assert env is not None
        self.features = observe(self.builder, env.possible_agents, env.max_tasks, obs, infos,
                                in_play)
        return self.features.obs

    def step(self, slot_actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool, bool]:
        """Act; returns ``(obs, rewards, done, truncated)``. When ``done``, ``obs`` are the
        terminal observations and the caller resets the copy."""
        env, feats = self.env, self.features
        assert env is not None and feats is not None
        actions = self.builder.to_env_actions(slot_actions, feats, self.invalid)
        acting = list(env.agents)
        obs, rewards, _, _, infos = env.step(
            {a: int(actions[env.agent_index[a]]) for a in acting})
        self.episode_steps += 1
        r = np.zeros(self.m, dtype=np.float32)
        for agent in acting:
            r[env.agent_index[agent]] = rewards[agent]
        done = not env.agents
        # terminal observations: every robot that just acted; else the robots still in play
        self._observe(obs, infos, acting if done else env.agents)
        truncated = done and bool(env.metrics()["truncated"])
        assert self.features is not None
        return self.features.obs, r, done, truncated

    def metrics(self) -> dict[str, Any]:
        """The env's episode metrics so far."""
        assert self.env is not None
        return self.env.metrics()


def spaces_for(config: FeatureConfig) -> tuple[gymnasium.spaces.Box, gymnasium.spaces.Discrete]:
    """Observation and action spaces of one robot."""
    obs = gymnasium.spaces.Box(-CLIP, CLIP, (config.size,), dtype=np.float32)
    return obs, gymnasium.spaces.Discrete(config.n_actions)


class MRTAVecEnv(VecEnv):
    """One sub-env per robot of every copy; ``samplers`` gives each copy's team and worlds.

    ``infos[i]`` of the first robot of a copy whose episode ended also carries ``metrics``
    (the env's completion time, team size and task count of that episode).
    """

    render_mode = None

    def __init__(self, samplers: Sequence[WorldSampler],
                 features: FeatureConfig | None = None) -> None:
        self.feature_config = features or FeatureConfig()
        builder = FeatureBuilder(self.feature_config)
        self.runners = [TeamRunner(s, builder) for s in samplers]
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
        runner = self.runners[c]
        assert runner.features is not None
        self._obs[self._span(c)] = obs
        self._masks[self._span(c)] = runner.features.masks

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
                infos[span.start]["metrics"] = self._summary(runner)
                obs = runner.reset()
            self._store(c, obs)
        self._actions = None
        return self._obs.copy(), rewards, dones, infos

    @staticmethod
    def _summary(runner: TeamRunner) -> dict[str, Any]:
        met = runner.metrics()
        return {"completion_time": met["completion_time"], "robots": runner.m,
                "tasks": int(runner.env.max_tasks) if runner.env else 0,
                "all_tasks_complete": met["all_tasks_complete"],
                "steps": runner.episode_steps}

    def action_masks(self) -> np.ndarray:
        """(num_envs, n_actions) bool masks of the current observations."""
        return self._masks.copy()

    def close(self) -> None:
        for runner in self.runners:
            if runner.env is not None:
                runner.env.close()

    # ------------------------------------------------------------ per-sub-env access
    def _copy_of(self, i: int) -> int:
        return int(np.searchsorted(self.offsets, i, side="right") - 1)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        idx = list(self._get_indices(indices))
        if attr_name == "action_masks":
            return [lambda i=i: self._masks[i].copy() for i in idx]
        if attr_name == "render_mode":
            return [None] * len(idx)
        return [getattr(self.runners[self._copy_of(i)].env, attr_name) for i in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for c in sorted({self._copy_of(i) for i in self._get_indices(indices)}):
            setattr(self.runners[c].env, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        idx = list(self._get_indices(indices))
        if method_name == "action_masks":
            return [self._masks[i].copy() for i in idx]
        return [getattr(self.runners[self._copy_of(i)].env, method_name)(
            *method_args, **method_kwargs) for i in idx]

    def env_is_wrapped(self, wrapper_class: type[gymnasium.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))


class SingleRobotEnv(gymnasium.Env):
    """A one-robot team as a plain Gymnasium env with the same features, actions, rewards
    and ``action_masks()``: for SB3's ``check_env`` and single-agent tools. ``invalid``: a
    masked action counts as 0, no new assignment (``"wait"``, the default, so that tools
    that sample without masks work) or raises ``ValueError`` (``"raise"``)."""

    metadata = {"render_modes": []}

    def __init__(self, sampler: WorldSampler, features: FeatureConfig | None = None,
                 invalid: str = "wait") -> None:
        if sampler.num_robots != 1:
            raise ValueError(f"SingleRobotEnv needs a one-robot sampler, got "
                             f"{sampler.num_robots} robots")
        self.feature_config = features or FeatureConfig()
        self.runner = TeamRunner(sampler, FeatureBuilder(self.feature_config), invalid)
        self.observation_space, self.action_space = spaces_for(self.feature_config)

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None:
            self.runner.seed(seed)
        return self.runner.reset()[0].copy(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, r, done, truncated = self.runner.step(np.array([int(action)]))
        info = {"metrics": MRTAVecEnv._summary(self.runner)} if done else {}
        return obs[0].copy(), float(r[0]), done and not truncated, truncated, info

    def action_masks(self) -> np.ndarray:
        """(n_actions,) bool mask of the current observation."""
        assert self.runner.features is not None
        return self.runner.features.masks[0].copy()


def make_samplers(robots: Sequence[int], tasks: Sequence[int], worlds_dir: str | Path | None,
                  copies: int = 1, env_kwargs: Mapping[str, Any] | None = None
                  ) -> list[WorldSampler]:
    """One sampler per team size in ``robots`` (``copies`` of each), every one drawing
    ``tasks`` counts."""
    wd = None if worlds_dir is None else str(worlds_dir)
    return [WorldSampler(int(m), tuple(int(n) for n in tasks), wd, dict(env_kwargs or {}))
            for m in robots for _ in range(copies)]
