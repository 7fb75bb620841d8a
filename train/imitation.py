"""Behaviour-cloning warm start: imitate a scripted allocator before PPO fine-tuning.

A scripted teacher (greedy by default) runs episodes on generated worlds of the training
team sizes; at every decision each robot that may claim something gets a sample: its
features, its slot mask and the slot of the teacher's choice (0 when the teacher gave it no
task; robots whose teacher task is not among their ``k_tasks`` slots are left out). The
policy is fitted to these labels (cross-entropy over the valid slots) and the value head to
each robot's discounted return of the training reward (every robot's samples, busy or not),
so PPO starts from the teacher's behaviour with a critic that already knows it. Without it,
a freshly initialised policy often prefers "wait", and its deterministic action stalls.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from mrta_env import MRTAParallelEnv
from mrta_env.api.features import OWN, SLOT_NEARER, TASK, FeatureBuilder, observe

from .vec_env import make_samplers

__all__ = ["NearestUncontested", "collect", "fit", "make_teacher", "pretrain"]


class NearestUncontested:
    """A rule over the slot features, usable as a teacher: claim the nearest task for which
    no free robot that may claim it is nearer; if there is none, the nearest task (never
    wait). It has SB3's ``predict`` so that :class:`policies.learned.LearnedAllocator` runs
    it."""

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True, action_masks: np.ndarray | None = None
                ) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation)
        masks = np.asarray(action_masks, dtype=bool)
        k = masks.shape[1] - 1
        nearer = obs[:, OWN + TASK * np.arange(k) + SLOT_NEARER]
        uncontested = masks[:, 1:] & (nearer == 0)
        first_free = np.where(uncontested.any(axis=1), uncontested.argmax(axis=1),
                              masks[:, 1:].argmax(axis=1))
        return np.where(masks[:, 1:].any(axis=1), first_free + 1, 0), None


def make_teacher(spec: str, num_robots: int, features: Any) -> Any:
    """The teacher for a team of ``num_robots`` from ``spec``: an allocator name
    (``greedy``, ``auction``, ... or ``nearest_uncontested``) or per team size
    ``"5:nearest_uncontested,15:auction,auction"`` (an entry without a size is the default)."""
    import policies
    from policies.learned import LearnedV1Allocator

    table: dict[int | None, str] = {}
    for part in spec.split(","):
        size, _, name = part.strip().rpartition(":")
        table[int(size) if size else None] = name
    name = table.get(num_robots, table.get(None))
    if name is None:
        raise ValueError(f"teacher spec {spec!r} names no teacher for {num_robots} robots")
    if name == "nearest_uncontested":
        return LearnedV1Allocator(model=NearestUncontested(), features=features)
    return policies.make_allocator(name)


def _labels(feats: Any, agents: tuple[str, ...], actions: dict[str, int]) -> np.ndarray:
    """Teacher slot per robot: 0 = no task, j = slot j - 1, -1 = not imitable."""
    m = len(agents)
    out = np.full(m, -1, dtype=np.int64)
    for i in np.flatnonzero(feats.masks[:, 1:].any(axis=1)):
        a = int(actions.get(agents[i], 0))
        if a == 0:
            out[i] = 0
            continue
        hit = np.flatnonzero(feats.slots[i] == a - 1)
        if len(hit):
            out[i] = int(hit[0]) + 1
    return out


def _episode(env: MRTAParallelEnv, teacher: Any, builder: FeatureBuilder, seed: int,
             gamma: float, student: Any = None) -> dict[str, np.ndarray]:
    """One episode labelled by the teacher; (steps * robots) rows of obs, masks, labels,
    returns. With a ``student`` allocator, the student acts (DAgger: the teacher labels the
    states the student visits); the returns are then the student's."""
    from policies import TeamSpec, apply_decision

    observations, infos = env.reset(seed=seed)
    teacher.reset(TeamSpec.from_env(env), seed=seed)
    if student is not None:
        student.reset(TeamSpec.from_env(env), seed=seed)
    agents = tuple(env.possible_agents)
    obs, masks, labels, rewards = [], [], [], []
    while env.agents:
        feats = observe(builder, agents, env.max_tasks, observations, infos, env.agents)
        decision = teacher.decide(observations, infos)
        labels.append(_labels(feats, agents, decision.actions))
        if student is not None:
            decision = student.decide(observations, infos)
        acting = set(env.agents)
        observations, rew, _, _, infos = apply_decision(env, decision)
        obs.append(feats.obs)
        masks.append(feats.masks)
        rewards.append(np.array([rew.get(a, 0.0) if a in acting else 0.0 for a in agents]))
    r = np.array(rewards)
    ret = np.zeros_like(r)
    acc = np.zeros(len(agents))
    for t in range(len(r) - 1, -1, -1):
        acc = r[t] + gamma * acc
        ret[t] = acc
    return {"obs": np.concatenate(obs), "masks": np.concatenate(masks),
            "labels": np.concatenate(labels), "returns": ret.reshape(-1)}


def collect(cfg: Any, episodes: int, log: Callable[[str], None] | None = None,
            student: Any = None, seed_offset: int = 1, progress: bool = False
            ) -> dict[str, np.ndarray]:
    """Teacher-labelled data from ``episodes`` episodes over the training team sizes (in
    turn) on generated worlds drawn from ``cfg.seed + seed_offset``; ``student`` acts when
    given (DAgger); ``progress`` shows a bar of the episodes."""
    from .progress import bar

    samplers = make_samplers(cfg.robots, cfg.tasks, cfg.worlds_dir)
    builder = FeatureBuilder(cfg.features)
    rng = np.random.default_rng(cfg.seed + seed_offset)
    parts = []
    pbar = bar(episodes, "[bc] teacher episodes", "episode", progress)
    for k in range(episodes):
        sampler = samplers[k % len(samplers)]
        env = sampler.make(rng)
        teacher = make_teacher(cfg.teacher, sampler.num_robots, cfg.features)
        parts.append(_episode(env, teacher, builder, int(rng.integers(2**31 - 1)), cfg.gamma,
                              student))
        env.close()
        if pbar is not None:
            pbar.update(1)
        if log and (k + 1) % 20 == 0:
            log(f"[bc] {k + 1}/{episodes} teacher episodes")
    if pbar is not None:
        pbar.close()
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}


def fit(model: Any, data: dict[str, np.ndarray], epochs: int = 20, batch: int = 256,
        lr: float = 1e-3, seed: int = 0, log: Callable[[str], None] | None = None,
        progress: bool = False) -> dict[str, float]:
    """Fit the policy to the labels and the value head to the returns; returns the last
    epoch's losses and the slot accuracy on the labelled samples; ``progress`` shows a bar
    of the epochs with the losses."""
    import torch as th

    from .progress import bar

    policy = model.policy
    opt = th.optim.Adam(policy.parameters(), lr=lr)
    obs = th.as_tensor(data["obs"], dtype=th.float32)
    masks = data["masks"]
    labels = th.as_tensor(np.maximum(data["labels"], 0))
    use = th.as_tensor(data["labels"] >= 0)
    returns = th.as_tensor(data["returns"], dtype=th.float32)
    gen = th.Generator().manual_seed(seed)
    n = len(obs)
    stats: dict[str, float] = {}
    pbar = bar(epochs, "[bc] fitting", "epoch", progress)
    for epoch in range(epochs):
        tot_pi = tot_v = 0.0
        for idx in th.randperm(n, generator=gen).split(batch):
            values, logp, _ = policy.evaluate_actions(obs[idx], labels[idx],
                                                      action_masks=masks[idx.numpy()])
            sel = use[idx]
            pi_loss = -(logp[sel]).mean() if sel.any() else th.zeros(())
            v_loss = th.nn.functional.mse_loss(values.flatten(), returns[idx])
            loss = pi_loss + 0.5 * v_loss
            opt.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
            opt.step()
            tot_pi += float(pi_loss.detach()) * len(idx)
            tot_v += float(v_loss.detach()) * len(idx)
        stats = {"pi_loss": tot_pi / n, "v_loss": tot_v / n}
        if pbar is not None:
            pbar.set_postfix(policy=f"{stats['pi_loss']:.3f}", value=f"{stats['v_loss']:.3f}")
            pbar.update(1)
        if log:
            log(f"[bc] epoch {epoch + 1}/{epochs}: policy {stats['pi_loss']:.4f}, "
                f"value {stats['v_loss']:.4f}")
    if pbar is not None:
        pbar.close()
    with th.no_grad():
        sel = np.flatnonzero(data["labels"] >= 0)
        pred, _ = model.predict(data["obs"][sel], deterministic=True,
                                action_masks=data["masks"][sel])
        stats["accuracy"] = float(np.mean(pred == data["labels"][sel])) if len(sel) else 0.0
    return stats


def pretrain(model: Any, cfg: Any, log: Callable[[str], None] | None = None,
             progress: bool = False) -> dict[str, float]:
    """Collect ``cfg.bc_episodes`` teacher episodes and fit ``model`` to them; ``progress``
    shows bars of both."""
    data = collect(cfg, cfg.bc_episodes, log, progress=progress)
    stats = fit(model, data, seed=cfg.seed, log=log, progress=progress)
    stats["samples"] = float((data["labels"] >= 0).sum())
    if log:
        log(f"[bc] {int(stats['samples'])} labelled samples, accuracy "
            f"{stats['accuracy']:.3f}")
    return stats
