"""Fresh worlds per episode, and a team that runs them in the features mode as plain arrays.

:class:`WorldSampler` draws one episode's env for a team (a task count, then task positions
by the thesis's rules or a task file). :class:`TeamRunner` plays episodes of such envs with
``observation="features"``, ``agent_set="constant"`` and ``infos="numeric"``: every robot's
feature vector and slot mask as ``(m, ...)`` arrays, slot actions in, the team reward per
robot out, a new world at every reset. The one-robot Gymnasium view
(:mod:`mrta_env.api.single`) and the training VecEnv of :mod:`train` both stand on it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..config import FeatureConfig
from ..sim.placement import sample_tasks
from .env import MRTAParallelEnv

__all__ = ["TeamRunner", "WorldSampler"]


@dataclass(frozen=True)
class WorldSampler:
    """Draws one episode's env for a team of ``num_robots``: ``task_counts`` tasks (one drawn
    uniformly per episode) placed by the thesis's rules with ``inspections`` (low, high) each
    (capped at the team size: every inspection needs a distinct robot), or a task file of that
    count from ``worlds_dir``. ``env_kwargs`` (over the class's :attr:`defaults`) go to the
    env."""

    num_robots: int
    task_counts: tuple[int, ...] = (6, 12, 18, 24)
    worlds_dir: str | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    inspections: tuple[int, int] = (3, 5)

    defaults: ClassVar[Mapping[str, Any]] = {}

    def __post_init__(self) -> None:
        if self.num_robots < 1 or not self.task_counts or min(self.task_counts) < 1:
            raise ValueError(f"bad world sampler {self}")
        if self.worlds_dir is not None:
            from ..worlds import find_worlds

            found = find_worlds(self.worlds_dir, self.task_counts)
            object.__setattr__(self, "_files", {n: [str(p) for p in v] for n, v in found.items()})

    def make(self, rng: np.random.Generator, render_mode: str | None = None,
             **overrides: Any) -> MRTAParallelEnv:
        """A new env with a world drawn from ``rng``; ``overrides`` are env keys that win over
        ``env_kwargs``."""
        n = int(rng.choice(self.task_counts))
        kwargs: dict[str, Any] = {**self.defaults, **self.env_kwargs, **overrides,
                                  "num_robots": self.num_robots}
        if self.worlds_dir is not None:
            files = self._files[n]  # type: ignore[attr-defined]
            kwargs["task_file"] = files[int(rng.integers(len(files)))]
        else:
            lo, hi = (min(k, self.num_robots) for k in self.inspections)
            kwargs["tasks"] = sample_tasks(rng, n, inspections_range=(lo, hi))
        return MRTAParallelEnv(render_mode=render_mode, **kwargs)


class TeamRunner:
    """One team's episodes in the features mode, as arrays over its ``m`` robots.

    ``invalid``: a masked slot action raises ``ValueError`` (``"raise"``) or counts as 0, no
    new assignment (``"wait"``). After :meth:`reset` or :meth:`step`, ``obs`` (m, size)
    float32 and ``masks`` (m, k_tasks + 1) bool hold every robot's observation; a robot out
    of play (retired) observes zeros and may only wait, with reward 0, until its episode
    ends."""

    def __init__(self, sampler: WorldSampler, features: FeatureConfig | None = None,
                 invalid: str = "raise", render_mode: str | None = None) -> None:
        if invalid not in ("raise", "wait"):
            raise ValueError(f"invalid must be 'raise' or 'wait', got {invalid!r}")
        self.sampler, self.invalid, self.render_mode = sampler, invalid, render_mode
        self.features = features or FeatureConfig()
        self.m = sampler.num_robots
        self.rng = np.random.default_rng()
        self.env: MRTAParallelEnv | None = None
        self.obs = np.zeros((self.m, self.features.size), dtype=np.float32)
        self.masks = np.zeros((self.m, self.features.n_actions), dtype=bool)
        self.episode_steps = 0

    def seed(self, seed: int | None) -> None:
        """Restart the team's world and episode stream from ``seed``."""
        self.rng = np.random.default_rng(seed)

    def reset(self) -> np.ndarray:
        """Start an episode in a new world; returns the observations (m, size)."""
        if self.env is not None:
            self.env.close()
        self.env = self.sampler.make(self.rng, self.render_mode, observation="features",
                                     features=self.features, agent_set="constant",
                                     infos="numeric")
        obs, _ = self.env.reset(seed=int(self.rng.integers(2**31 - 1)))
        self.episode_steps = 0
        return self._store(obs)

    def _store(self, obs: Mapping[str, Any]) -> np.ndarray:
        assert self.env is not None
        agents = self.env.possible_agents
        self.obs = np.stack([obs[a]["observation"] for a in agents])
        self.masks = np.stack([obs[a]["action_mask"] for a in agents]).astype(bool)
        return self.obs

    def _checked(self, slot_actions: np.ndarray) -> np.ndarray:
        a = np.asarray(slot_actions, dtype=np.int64).reshape(-1)
        n = self.masks.shape[1]
        if a.shape != (self.m,) or (a < 0).any() or (a >= n).any():
            raise ValueError(f"expected {self.m} slot actions in [0, {n - 1}], got "
                             f"{a.tolist()}")
        bad = ~self.masks[np.arange(self.m), a]
        if bad.any():
            if self.invalid != "wait":
                raise ValueError(f"masked slot action(s) {a[bad].tolist()} for robot(s) "
                                 f"{np.flatnonzero(bad).tolist()}")
            a = np.where(bad, 0, a)
        return a

    def step(self, slot_actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool, bool]:
        """Act; returns ``(obs, rewards, done, truncated)``. When ``done``, ``obs`` are the
        terminal observations and the caller resets the team."""
        env = self.env
        assert env is not None
        a = self._checked(slot_actions)
        obs, rewards, _, _, _ = env.step({agent: int(a[env.agent_index[agent]])
                                          for agent in env.agents})
        self.episode_steps += 1
        r = np.array([rewards.get(agent, 0.0) for agent in env.possible_agents],
                     dtype=np.float32)
        done = not env.agents
        truncated = done and bool(env.metrics()["truncated"])
        return self._store(obs), r, done, truncated

    def metrics(self) -> dict[str, Any]:
        """The env's episode metrics so far."""
        assert self.env is not None
        return self.env.metrics()

    def summary(self) -> dict[str, Any]:
        """Completion time (s), team size, task count, whether every task was completed and
        the decision steps of the episode so far."""
        met = self.metrics()
        return {"completion_time": met["completion_time"], "robots": self.m,
                "tasks": int(self.env.max_tasks) if self.env else 0,
                "all_tasks_complete": met["all_tasks_complete"],
                "steps": self.episode_steps}
