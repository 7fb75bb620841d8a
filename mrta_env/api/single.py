"""The single-robot view: a one-robot team as a plain Gymnasium env, registered as
``mrta/SingleRobot-v0``.

>>> import gymnasium, mrta_env
>>> env = gymnasium.make("mrta/SingleRobot-v0", task_counts=(6,))
>>> obs, info = env.reset(seed=0)  # obs: the 82 features; info["action_mask"]: 7 slots

Observation: the count-independent features of :mod:`mrta_env.api.features`,
``Box(-10, 10, (10 + 9 * k_tasks + 6 * k_mates,), float32)`` (82 numbers by default).
Action: a slot action, ``Discrete(k_tasks + 1)``: 0 = no new assignment, j = claim the task
in slot j - 1. The valid actions are ``info["action_mask"]`` (int8, after every reset and
step) and :meth:`SingleRobotEnv.action_masks` (bool, what sb3-contrib's ``MaskablePPO``
calls). ``invalid="wait"`` (default) turns a masked action into 0, so that tools that
sample without masks work; ``"raise"`` raises ``ValueError``.

Every reset draws a new world: ``task_counts`` tasks (one count drawn per episode) placed by
the thesis's rules, one inspection each (a team of one inspects each task once), or a task
file of that count from ``worlds_dir``. Reward: the env's team reward (``rewards=``,
default -1 per simulated second while work remains, +1 per inspection, +5 per task
completed). The episode terminates when every task is done; truncation at ``max_time``
(s). Other keyword arguments are :class:`mrta_env.EnvConfig` keys. It needs only the core
install (no torch, no stable-baselines3).

The registration declares ``max_episode_steps=`` :data:`MAX_EPISODE_STEPS` (500 decision
steps, Gymnasium's ``TimeLimit``): a guard above the env's own truncation at ``max_time``
(1800 s), which in the default event-driven stepping comes first: a robot that claims
takes about one step per task (6 to 24), one that always waits 180 steps (one per
``redecide_after`` = 10 s). With ``decision_mode="fixed"`` steps are shorter; pass
``max_episode_steps=None`` or another bound to ``gymnasium.make``. It also declares a vector
entry point, :func:`make_vector`, so that ``gymnasium.make_vec("mrta/SingleRobot-v0",
num_envs=8)`` gives a :class:`SingleRobotVectorEnv`: independent worlds stepped in turn,
with ``action_masks()`` for all of them.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from ..config import FeatureConfig
from .sampler import TeamRunner, WorldSampler

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "SingleRobotEnv", "SingleRobotVectorEnv",
           "make_vector", "register"]

ENV_ID = "mrta/SingleRobot-v0"
MAX_EPISODE_STEPS = 500  # Gymnasium's TimeLimit of the registration (decision steps)


class SingleRobotEnv(gymnasium.Env):
    """One robot with the count-independent features and slot actions (see the module
    docstring). ``sampler`` replaces ``task_counts``/``worlds_dir``/``env_kwargs`` (it must
    draw one-robot teams); ``features`` a :class:`FeatureConfig` or dict of its keys."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, task_counts: tuple[int, ...] = (6, 12, 18, 24),
                 worlds_dir: str | None = None, features: FeatureConfig | dict | None = None,
                 invalid: str = "wait", render_mode: str | None = None,
                 sampler: WorldSampler | None = None, **env_kwargs: Any) -> None:
        if sampler is None:
            sampler = WorldSampler(1, tuple(int(n) for n in task_counts), worlds_dir,
                                   env_kwargs)
        elif env_kwargs:
            raise TypeError("give env keys through the sampler's env_kwargs, not both")
        if sampler.num_robots != 1:
            raise ValueError(f"SingleRobotEnv needs a one-robot sampler, got "
                             f"{sampler.num_robots} robots")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or "
                             f"None, got {render_mode!r}")
        if isinstance(features, dict):
            features = FeatureConfig(**features)
        self.feature_config = features or FeatureConfig()
        self.render_mode = render_mode
        self.runner = TeamRunner(sampler, self.feature_config, invalid, render_mode)
        self.observation_space = gymnasium.spaces.Box(-10.0, 10.0, (self.feature_config.size,),
                                                      dtype=np.float32)
        self.action_space = gymnasium.spaces.Discrete(self.feature_config.n_actions)

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            self.runner.seed(seed)
        obs = self.runner.reset()[0].copy()
        return obs, self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, r, done, truncated = self.runner.step(np.array([int(action)]))
        info = self._info()
        if done:
            info["metrics"] = self.runner.summary()
        return obs[0].copy(), float(r[0]), done and not truncated, truncated, info

    def _info(self) -> dict[str, Any]:
        return {"action_mask": self.runner.masks[0].astype(np.int8)}

    def action_masks(self) -> np.ndarray:
        """(k_tasks + 1,) bool: the valid actions now."""
        return self.runner.masks[0].copy()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self.runner.env is None:
            gymnasium.logger.warn("render() needs a render_mode and a reset() first")
            return None
        return self.runner.env.render()

    def close(self) -> None:
        if self.runner.env is not None:
            self.runner.env.close()


class SingleRobotVectorEnv(gymnasium.vector.SyncVectorEnv):
    """``num_envs`` independent :class:`SingleRobotEnv` worlds, stepped one after another
    (Gymnasium's ``SyncVectorEnv``, next-step autoreset), plus :meth:`action_masks`."""

    def action_masks(self) -> np.ndarray:
        """(num_envs, k_tasks + 1) bool: each world's valid actions now."""
        return np.stack(self.call("action_masks"))


def make_vector(num_envs: int = 1, max_episode_steps: int | None = MAX_EPISODE_STEPS,
                **kwargs: Any) -> SingleRobotVectorEnv:
    """The vector entry point of :data:`ENV_ID` (``gymnasium.make_vec``): ``num_envs``
    copies of ``SingleRobotEnv(**kwargs)``, each in a ``TimeLimit`` of ``max_episode_steps``
    decision steps (None: none)."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
            or num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")

    def one() -> gymnasium.Env:
        env: gymnasium.Env = SingleRobotEnv(**kwargs)
        if max_episode_steps is not None:
            env = gymnasium.wrappers.TimeLimit(env, max_episode_steps)
        return env

    return SingleRobotVectorEnv([one for _ in range(int(num_envs))])


def register() -> None:
    """Register :data:`ENV_ID` with Gymnasium (once; later calls do nothing): the entry
    point :class:`SingleRobotEnv`, ``max_episode_steps`` :data:`MAX_EPISODE_STEPS` and the
    vector entry point :func:`make_vector`."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="mrta_env.api.single:SingleRobotEnv",
                           vector_entry_point="mrta_env.api.single:make_vector",
                           max_episode_steps=MAX_EPISODE_STEPS)
