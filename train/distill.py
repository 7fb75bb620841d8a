"""Learning from the look-ahead planner: behaviour cloning, then DAgger, in the kinematic model.

**Collection** (:func:`collect`): episodes on generated worlds of the training team sizes
and task counts (never the shipped evaluation worlds), in the event-driven kinematic model.
At every decision each robot that chooses (free, in play, with a task it may claim) gives
one sample: its set observation (:mod:`policies.learned.sets`, padded to
:class:`~train.set_env.Pads`), its action mask and the teacher's action for it (``j + 1``:
the teacher claimed task ``j`` for it; ``0``: the teacher gave it nothing). A teacher action
that the learner's mask forbids (waiting where the learner may not: nothing held and no
arrival to come) is kept as the sample's label ``-1`` (not imitated). With ``queue=True``
the masks also allow the queue actions (:mod:`policies.learned.sets`) and a robot the
teacher gave nothing is labelled with the first task of its list in the teacher's plan
(:func:`plan_heads`), held or not. In behaviour cloning the teacher acts; in DAgger the
learner acts (the learned allocator, deterministic, with the current weights) and the
teacher, called at every decision of the same episode, only labels the states the learner
visits. The value target of each sample is the discounted return of the training reward from
that decision on, under the policy that acted. Episodes run in ``workers`` processes
(forked), each episode seeded from the collection's seed: the same seeds, the same data.

**The teacher's work budget**: lookahead's annealing steps per decision, ``plan_iterations``
after a new plan and ``iterations`` when its plan is kept (the learner's deviations force new
plans, so in DAgger nearly every label costs ``plan_iterations``); :data:`TEACHER` is the
default.

**Fitting** (:func:`fit`): cross-entropy of the masked policy over the labelled samples and
0.5 x the mean squared error of the value head, Adam, minibatches, a fixed number of epochs;
DAgger fits on the union of every round's samples.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines.workers import init_worker
from policies import Decision, TeamSpec, apply_decision, make_allocator, reset_options
from policies.common.snapshot import snapshot
from policies.learned import LearnedAllocator, NetConfig, SetNet, build_sets
from policies.rollout import with_boards

from .set_env import KEYS, Pads, decision_rows, pad
from .vec_env import WorldSampler

__all__ = ["TEACHER", "Dataset", "collect", "fit", "label_accuracy", "plan_heads",
           "teacher_labels", "worker_pool"]

TEACHER = "lookahead[plan_iterations=500,iterations=200]"


@dataclass
class Dataset:
    """Samples: ``obs`` (key -> (N, ...) float32), ``masks`` (N, pads.tasks + 1) bool,
    ``labels`` (N,) the teacher's action (-1: not imitable), ``returns`` (N,) value
    targets; ``stats`` of the collection (episodes, decisions, seconds, teacher seconds)."""

    obs: dict[str, np.ndarray]
    masks: np.ndarray
    labels: np.ndarray
    returns: np.ndarray
    stats: dict[str, float]

    def __len__(self) -> int:
        return len(self.labels)

    @classmethod
    def join(cls, parts: Sequence[Dataset]) -> Dataset:
        parts = [p for p in parts if len(p)]
        if not parts:
            raise ValueError("no samples to join")
        stats: dict[str, float] = {}
        for p in parts:
            for k, v in p.stats.items():
                stats[k] = stats.get(k, 0.0) + v
        return cls({k: np.concatenate([p.obs[k] for p in parts]) for k in KEYS},
                   np.concatenate([p.masks for p in parts]),
                   np.concatenate([p.labels for p in parts]),
                   np.concatenate([p.returns for p in parts]), stats)


def _episode(job: tuple[WorldSampler, int, str, Any, Pads, float, str, bool]) -> Dataset:
    """One labelled episode: ``(sampler, seed, teacher, learner params or None, pads,
    gamma, motion, queue)``."""
    sampler, seed, teacher_name, params, pads, gamma, motion, queue = job
    rng = np.random.default_rng(seed)
    env = sampler.make(rng, observation="none", motion=motion)
    teacher = make_allocator(teacher_name)
    learner = None
    if params is not None:
        cfg, weights = params
        learner = LearnedAllocator(model=SetNet(cfg, weights, source="the learner",
                                                actions="queue" if queue else "claim"))
    actor = learner if learner is not None else teacher
    ep_seed = int(rng.integers(2**31 - 1))
    observations, infos = env.reset(seed=ep_seed, options=reset_options(actor) or None)
    team = TeamSpec.from_env(env)
    teacher.reset(team, seed=ep_seed)
    if learner is not None:
        learner.reset(team, seed=ep_seed)
    agents = tuple(env.possible_agents)
    obs_parts: list[dict[str, np.ndarray]] = []
    masks, labels, step_of, rewards = [], [], [], []
    t_teacher = 0.0
    t0 = time.perf_counter()
    steps = 0
    while env.agents:
        boards = with_boards(env, infos)
        snap = snapshot(agents, observations, boards)
        assert snap is not None
        rows = decision_rows(snap)
        t1 = time.perf_counter()
        told = teacher.decide(observations, boards)
        t_teacher += time.perf_counter() - t1
        if len(rows):
            padded, mask = pad(build_sets(snap.board, snap.eligible[rows], rows, queue=queue),
                               pads)
            act = teacher_labels(teacher, told, agents, rows, queue)
            ok = mask[np.arange(len(rows)), act]
            obs_parts.append(padded)
            masks.append(mask)
            labels.append(np.where(ok, act, -1))
            step_of.append(np.full(len(rows), steps))
        decision = learner.decide(observations, boards) if learner is not None else told
        observations, rew, _, _, infos = apply_decision(env, decision)
        live = [v for v in rew.values() if v != 0.0]  # the team reward (0 out of play)
        rewards.append(float(live[0]) if live else 0.0)
        steps += 1
    env.close()
    stats = {"episodes": 1.0, "decisions": float(steps), "seconds": time.perf_counter() - t0,
             "teacher_seconds": t_teacher}
    if not labels:
        empty = {k: np.zeros((0,) + v, np.float32) for k, v in _shapes(pads).items()}
        return Dataset(empty, np.zeros((0, pads.tasks + 1), bool), np.zeros(0, np.int64),
                       np.zeros(0, np.float32), stats)
    ret = np.zeros(steps)
    acc = 0.0
    for t in range(steps - 1, -1, -1):
        acc = rewards[t] + gamma * acc
        ret[t] = acc
    at = np.concatenate(step_of)
    lab = np.concatenate(labels)
    stats["samples"] = float(len(lab))
    stats["imitable"] = float((lab >= 0).sum())
    return Dataset({k: np.concatenate([p[k] for p in obs_parts]) for k in KEYS},
                   np.concatenate(masks), lab, ret[at].astype(np.float32), stats)


def teacher_labels(teacher: Any, decision: Decision, agents: tuple[str, ...], rows: np.ndarray,
                   queue: bool = True) -> np.ndarray:
    """The teacher's action for each deciding robot ``rows``: ``j + 1`` (it claimed task
    ``j``) or 0 (nothing); with ``queue``, a robot given nothing is labelled with its plan
    head (:func:`plan_heads`)."""
    act = np.array([int(decision.actions.get(agents[r], 0)) for r in rows], dtype=np.int64)
    return plan_heads(teacher, rows, act) if queue else act


def plan_heads(teacher: Any, rows: np.ndarray, act: np.ndarray) -> np.ndarray:
    """The queue labels: the teacher's claims ``act`` (0 = none) and, for a robot it gave
    nothing, the first task of its plan (``j + 1``; a task held or claimed by another, which
    the robot is planned to take next) when the teacher keeps a plan (lookahead's ``plan``,
    one task list per robot), else 0."""
    plan = getattr(teacher, "plan", None)
    if not plan:
        return act
    out = act.copy()
    for i, r in enumerate(rows):
        if out[i] == 0 and r < len(plan) and plan[r]:
            out[i] = int(plan[r][0]) + 1
    return out


def _shapes(pads: Pads) -> dict[str, tuple[int, ...]]:
    from .set_env import observation_space

    space = observation_space(pads)
    return {k: space[k].shape for k in KEYS}


def worker_pool(workers: int) -> Any:
    """The collection's pool of ``workers`` forked processes, started by the sweep workers'
    initializer (:func:`baselines.workers.init_worker`: SIGTERM's default action, Ctrl-C left
    to the parent, an end with the parent). A forked worker inherits whatever SIGTERM handler
    the parent has installed (a library's, a test runner's); one that a ``terminate`` reached
    before its initializer ran swallowed the signal and then blocked on the task queue, and
    the pool waited for it forever (seen in CI). So the workers are forked while SIGTERM has
    its default action in the parent too (from the main thread, when the parent's handler is
    a Python one; it is put back at once), and :func:`collect` closes its pool and joins it
    rather than terminating it."""
    ctx = multiprocessing.get_context("fork")

    def start() -> Any:
        return ctx.Pool(workers, initializer=init_worker, initargs=(os.getpid(),))

    main = threading.current_thread() is threading.main_thread()
    handler = signal.getsignal(signal.SIGTERM) if main else None
    if handler is None or handler is signal.SIG_DFL:  # not ours to change, or nothing to do
        return start()
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        return start()
    finally:
        signal.signal(signal.SIGTERM, handler)


def collect(samplers: Sequence[WorldSampler], episodes: int, seed: int, teacher: str, pads: Pads,
            gamma: float, learner: tuple[NetConfig, dict[str, np.ndarray]] | None = None,
            workers: int = 1, motion: str = "kinematic",
            progress: Callable[[int], None] | None = None, queue: bool = False) -> Dataset:
    """``episodes`` labelled episodes (team sizes in turn over ``samplers``), seeded from
    ``seed``; ``learner`` (a network config and its parameters) acts when given (DAgger),
    else the teacher; ``workers`` processes; ``progress(done)`` after each episode;
    ``queue``: masks with the queue actions and the teacher's plan heads as labels
    (:func:`plan_heads`)."""
    rng = np.random.default_rng(seed)
    jobs = [(samplers[k % len(samplers)], int(rng.integers(2**31 - 1)), teacher, learner, pads,
             gamma, motion, queue) for k in range(episodes)]
    parts: list[Dataset] = []
    if workers <= 1:
        for job in jobs:
            parts.append(_episode(job))
            if progress:
                progress(len(parts))
    else:
        with worker_pool(workers) as pool:
            for part in pool.imap(_episode, jobs):
                parts.append(part)
                if progress:
                    progress(len(parts))
            pool.close()  # every episode is in: let the workers finish, nothing to kill
            pool.join()
    return Dataset.join(parts)


def fit(net: Any, data: Dataset, epochs: int = 10, batch: int = 512, lr: float = 1e-3,
        seed: int = 0, value_coef: float = 0.5,
        log: Callable[[str], None] | None = None) -> dict[str, float]:
    """Fit a :class:`~train.set_policy.SetNetTorch` to ``data`` (see the module docstring);
    returns the last epoch's mean losses and the accuracy on the imitable samples."""
    import torch as th

    gen = th.Generator().manual_seed(seed)
    opt = th.optim.Adam(net.parameters(), lr=lr)
    obs = {k: th.as_tensor(v) for k, v in data.obs.items()}
    masks = th.as_tensor(data.masks)
    labels = th.as_tensor(np.maximum(data.labels, 0))
    use = th.as_tensor(data.labels >= 0)
    returns = th.as_tensor(data.returns)
    n = len(data)
    stats: dict[str, float] = {}
    for epoch in range(epochs):
        tot_pi = tot_v = 0.0
        for idx in th.randperm(n, generator=gen).split(batch):
            logits, values = net({k: v[idx] for k, v in obs.items()})
            logits = logits.masked_fill(~masks[idx], -1e9)
            logp = th.log_softmax(logits, dim=1).gather(1, labels[idx, None])[:, 0]
            sel = use[idx]
            pi_loss = -(logp[sel]).mean() if sel.any() else logits.new_zeros(())
            v_loss = th.nn.functional.mse_loss(values, returns[idx])
            loss = pi_loss + value_coef * v_loss
            opt.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
            opt.step()
            tot_pi += float(pi_loss.detach()) * len(idx)
            tot_v += float(v_loss.detach()) * len(idx)
        stats = {"pi_loss": tot_pi / n, "v_loss": tot_v / n}
        if log:
            log(f"epoch {epoch + 1}/{epochs}: policy {stats['pi_loss']:.4f}, value "
                f"{stats['v_loss']:.4f}")
    stats["accuracy"] = label_accuracy(net, data)
    return stats


def label_accuracy(net: Any, data: Dataset, batch: int = 4096) -> float:
    """The share of imitable samples where the network's most likely valid action is the
    teacher's."""
    import torch as th

    sel = np.flatnonzero(data.labels >= 0)
    if not len(sel):
        return 0.0
    hits = 0
    with th.no_grad():
        for lo in range(0, len(sel), batch):
            idx = sel[lo:lo + batch]
            logits, _ = net({k: th.as_tensor(v[idx]) for k, v in data.obs.items()})
            logits = logits.masked_fill(~th.as_tensor(data.masks[idx]), -1e9)
            hits += int((logits.argmax(dim=1).numpy() == data.labels[idx]).sum())
    return hits / len(sel)
