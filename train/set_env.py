"""The training side of the set observation: fixed-shape padding for SB3, and a ``VecEnv``
that steps many copies of the kinematic model with one sub-env per robot.

SB3 needs fixed-shape observations, so the sets of :mod:`policies.learned.sets` are padded to
:class:`Pads` (``tasks`` task tokens, ``mates`` teammate tokens) with validity masks; the
network attends with the masks and has no per-slot weights, so the padding changes nothing
it computes (a test checks that a model's scores do not depend on it), and the allocator
evaluates the same weights on the unpadded sets of any team or board.

:class:`SetVecEnv` is an SB3 ``VecEnv``: every robot of every env copy is one sub-env (index
``offset[copy] + robot``), one shared policy acts for all. Each copy keeps its team size and
draws a fresh world each episode (:class:`train.vec_env.WorldSampler`), runs it in the
event-driven kinematic model (``motion="kinematic"``, decision at every event) with the
learned allocator's retire rule (``auto_retire``) and ``agent_set="constant"`` (a retired
robot stays, may only wait, reward 0). Actions: ``0`` wait, ``j + 1`` claim task ``j``, the
env's own action ids; with ``queue=True`` also the queue actions of
:mod:`policies.learned.sets` (a held task), which the env receives as waiting. Masks via
``env_method("action_masks")``; SB3 seeding through ``_seeds``; a copy whose episode ended
is reset inside ``step_wait`` with ``terminal_observation``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from mrta_env import MRTAParallelEnv
from policies.common.snapshot import Snapshot, snapshot
from policies.learned.sets import (
    CLIP,
    MATE_FEATURES,
    OWN_FEATURES,
    TASK_FEATURES,
    SetObservation,
    build_sets,
)
from policies.rollout import with_boards

from .vec_env import SubEnvVec, WorldSampler

__all__ = ["KEYS", "Pads", "SetVecEnv", "decision_rows", "observation_space", "pad"]

KEYS = ("own", "tasks", "task_valid", "mates", "mate_valid")


@dataclass(frozen=True)
class Pads:
    """The padded token counts: ``tasks`` (at least the largest task count trained on) and
    ``mates`` (at least the largest team size minus one)."""

    tasks: int
    mates: int

    @classmethod
    def of(cls, robots: Sequence[int], tasks: Sequence[int]) -> Pads:
        return cls(tasks=max(tasks), mates=max(max(robots) - 1, 1))


def observation_space(pads: Pads) -> gymnasium.spaces.Dict:
    """The Dict space of one robot's padded observation."""
    box = gymnasium.spaces.Box
    return gymnasium.spaces.Dict({
        "own": box(-CLIP, CLIP, (len(OWN_FEATURES),), np.float32),
        "tasks": box(-CLIP, CLIP, (pads.tasks, len(TASK_FEATURES)), np.float32),
        "task_valid": box(0.0, 1.0, (pads.tasks,), np.float32),
        "mates": box(-CLIP, CLIP, (pads.mates, len(MATE_FEATURES)), np.float32),
        "mate_valid": box(0.0, 1.0, (pads.mates,), np.float32),
    })


def pad(obs: SetObservation, pads: Pads) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``obs`` padded to ``pads``: the dict of (r, ...) float32 arrays and the (r,
    pads.tasks + 1) action mask; ValueError when a set is larger than its pad."""
    r, n = obs.task_valid.shape
    k = obs.mate_valid.shape[1]
    if n > pads.tasks or k > pads.mates:
        raise ValueError(f"{n} tasks and {k} teammates do not fit the padding {pads}")
    out = {"own": obs.own.astype(np.float32),
           "tasks": np.zeros((r, pads.tasks, len(TASK_FEATURES)), np.float32),
           "task_valid": np.zeros((r, pads.tasks), np.float32),
           "mates": np.zeros((r, pads.mates, len(MATE_FEATURES)), np.float32),
           "mate_valid": np.zeros((r, pads.mates), np.float32)}
    out["tasks"][:, :n] = obs.tasks
    out["task_valid"][:, :n] = obs.task_valid
    out["mates"][:, :k] = obs.mates
    out["mate_valid"][:, :k] = obs.mate_valid
    mask = np.zeros((r, pads.tasks + 1), dtype=bool)
    mask[:, :n + 1] = obs.mask
    return out, mask


def decision_rows(snap: Snapshot) -> np.ndarray:
    """The robots that choose at this decision: free, in play, with a task to claim."""
    return np.flatnonzero(snap.free & snap.reported & snap.eligible.any(axis=1))


class _Copy:
    """One env copy: a team of ``m`` robots over fresh worlds."""

    def __init__(self, sampler: WorldSampler, pads: Pads, motion: str, queue: bool = False
                 ) -> None:
        self.sampler, self.pads, self.motion, self.queue = sampler, pads, motion, queue
        self.m = sampler.num_robots
        self.rng = np.random.default_rng()
        self.env: MRTAParallelEnv | None = None
        self.steps = 0
        self.obs: dict[str, np.ndarray] = {}
        self.mask = np.zeros((self.m, pads.tasks + 1), dtype=bool)
        self.claim = np.zeros((self.m, pads.tasks + 1), dtype=bool)  # the env's own actions

    def seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        if self.env is not None:
            self.env.close()
        self.env = self.sampler.make(self.rng, observation="none", motion=self.motion,
                                     agent_set="constant", infos="numeric")
        obs, infos = self.env.reset(seed=int(self.rng.integers(2**31 - 1)),
                                    options={"auto_retire": True})
        self.steps = 0
        self._observe(obs, infos)

    def _observe(self, obs: Mapping[str, Any], infos: Mapping[str, Any]) -> None:
        assert self.env is not None
        snap = snapshot(tuple(self.env.possible_agents), obs, with_boards(self.env, infos))
        assert snap is not None
        alive = np.flatnonzero(snap.reported)
        padded, mask = pad(build_sets(snap.board, snap.eligible[alive], alive, queue=self.queue),
                           self.pads)
        self.obs = {k: np.zeros((self.m,) + v.shape[1:], np.float32) for k, v in padded.items()}
        self.mask = np.zeros((self.m, self.pads.tasks + 1), dtype=bool)
        self.mask[:, 0] = True
        for key, value in padded.items():
            self.obs[key][alive] = value
        self.mask[alive] = mask
        self.claim = np.zeros_like(self.mask)
        self.claim[:, 0] = True
        n = snap.eligible.shape[1]
        self.claim[alive, 1:n + 1] = snap.eligible[alive]

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, bool, bool]:
        env = self.env
        assert env is not None
        bad = ~self.mask[np.arange(self.m), actions]
        if bad.any():
            raise ValueError(f"masked action(s) {actions[bad].tolist()} for robot(s) "
                             f"{np.flatnonzero(bad).tolist()}")
        # a queue action (a held task, queue=True) is carried out as waiting
        actions = np.where(self.claim[np.arange(self.m), actions], actions, 0)
        obs, rewards, _, _, infos = env.step({a: int(actions[env.agent_index[a]])
                                              for a in env.agents})
        self.steps += 1
        r = np.array([rewards.get(a, 0.0) for a in env.possible_agents], dtype=np.float32)
        done = not env.agents
        truncated = done and bool(env.metrics()["truncated"])
        if not done:
            self._observe(obs, infos)
        return r, done, truncated

    def summary(self) -> dict[str, Any]:
        assert self.env is not None
        met = self.env.metrics()
        return {"completion_time": met["completion_time"], "robots": self.m,
                "tasks": int(self.env.max_tasks), "all_tasks_complete": met["all_tasks_complete"],
                "steps": self.steps}


class SetVecEnv(SubEnvVec):
    """One sub-env per robot of every copy (see the module docstring). ``infos[i]`` of the
    first robot of a copy whose episode ended carries ``metrics`` (completion time, team
    size, task count, decision steps)."""

    render_mode = None

    def __init__(self, samplers: Sequence[WorldSampler], pads: Pads,
                 motion: str = "kinematic", queue: bool = False) -> None:
        self.pads = pads
        self.copies = [_Copy(s, pads, motion, queue) for s in samplers]
        sizes = [c.m for c in self.copies]
        if max(sizes) - 1 > pads.mates:
            raise ValueError(f"a team of {max(sizes)} does not fit the padding {pads}")
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        super().__init__(int(self.offsets[-1]), observation_space(pads),
                         gymnasium.spaces.Discrete(pads.tasks + 1))
        space = observation_space(pads)
        self._obs = {k: np.zeros((self.num_envs,) + space[k].shape, np.float32) for k in KEYS}
        self._masks = np.ones((self.num_envs, pads.tasks + 1), dtype=bool)
        self._actions: np.ndarray | None = None

    def _span(self, c: int) -> slice:
        return slice(int(self.offsets[c]), int(self.offsets[c + 1]))

    def _store(self, c: int) -> None:
        span, copy = self._span(c), self.copies[c]
        for k in KEYS:
            self._obs[k][span] = copy.obs[k]
        self._masks[span] = copy.mask

    def _out(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self._obs.items()}

    def reset(self) -> dict[str, np.ndarray]:
        for c, copy in enumerate(self.copies):
            seed = self._seeds[int(self.offsets[c])]
            if seed is not None:
                copy.seed(seed)
            copy.reset()
            self._store(c)
        self._reset_seeds()
        self._reset_options()
        return self._out()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)

    def step_wait(self) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, list[dict]]:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for c, copy in enumerate(self.copies):
            span = self._span(c)
            r, done, truncated = copy.step(self._actions[span])
            rewards[span] = r
            if done:
                dones[span] = True
                for i in range(span.start, span.stop):
                    infos[i] = {"terminal_observation": {k: self._obs[k][i].copy()
                                                         for k in KEYS},
                                "TimeLimit.truncated": truncated}
                infos[span.start]["metrics"] = copy.summary()
                copy.reset()
            self._store(c)
        self._actions = None
        return self._out(), rewards, dones, infos

    def action_masks(self) -> np.ndarray:
        """(num_envs, pads.tasks + 1) bool masks of the current observations."""
        return self._masks.copy()

    def _env_at(self, c: int) -> Any:
        return self.copies[c].env
