"""The first-generation learned allocator (``learned[version=1]``): a MaskablePPO policy over
the 82 count-independent features of :mod:`mrta_env.api.features`, kept for comparison.

>>> import policies
>>> allocator = policies.make_allocator("learned[version=1]")  # doctest: +SKIP
>>> allocator = policies.make_allocator("learned", path="runs/x/final.zip")  # doctest: +SKIP

At each decision every robot builds the count-independent features of
:mod:`mrta_env.api.features` from the shared board (its own pose, the nearest tasks it may
claim, the nearest teammates) and the shared policy picks a slot (wait, or one of those
tasks) with its deterministic (most likely valid) action; the slot is mapped back to the
env's action. Masks are respected: a slot that is not a claimable task is never chosen.
Every robot decides on its own from the same board, so there are no bids; claims that
collide are settled by the env (the nearest robot wins). Messages per decision: one ACCEPT
per claim, one PERFORMED per inspection. torch and stable-baselines3 are imported only when
a model is loaded (see :data:`TRAIN_INSTALL_HINT` for how to install them). It runs with
``coordination="ideal"`` only (its plug-in declares no robot protocol).

**Loading a model runs code.** A model zip is unpickled on load, so a model from a stranger
can run anything on your machine. Every model is checked against the SHA-256 recorded beside
it (``model.zip.sha256``, written by ``mrta train`` and ``train.ship``; the shipped model has
one) before it is loaded; a missing or different hash is refused with
:class:`~policies.learned.trust.UntrustedModelError` unless ``trust=True`` (see
:mod:`policies.learned.trust`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from mrta_env import Status
from mrta_env.api.features import MATE, OWN, TASK, FeatureBuilder, FeatureConfig
from mrta_env.sim.geometry import distances
from mrta_env.sim.messages import ACCEPT

from ..common.messages import BID
from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Broadcast, Decision
from .trust import verify_model

__all__ = ["DEFAULT_MODEL", "MODELS_DIR", "TRAIN_INSTALL_HINT", "LearnedV1Allocator",
           "Predictor", "feature_config_for", "load_model", "rebid"]

MODELS_DIR = Path(__file__).resolve().parent / "models"  # the models that ship with mrta
DEFAULT_MODEL = MODELS_DIR / "learned.zip"
TRAIN_INSTALL_HINT = ("the learned allocator and mrta train need torch and stable-baselines3 "
                      "with sb3-contrib: first pip install torch==2.13.0 (the CPU build; "
                      "other routes pull a multi-GB CUDA build), then pip install "
                      "'mrta[train]' (in a clone of the repository, make test installs both)")


class Predictor(Protocol):
    """What the allocator needs of a model: SB3's ``predict`` with action masks."""

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = False, action_masks: np.ndarray | None = None
                ) -> tuple[np.ndarray, Any]: ...


def load_model(path: str | os.PathLike[str], threads: int | None = 1,
               trust: bool = False) -> Any:
    """Load a MaskablePPO zip on the CPU. ``threads`` sets ``torch.set_num_threads`` (1 by
    default: on small machines torch's default thread pool spins and runs many times slower;
    None leaves it).

    Loading unpickles the file, which can run any code in it: the file is first checked
    against its recorded SHA-256 (:func:`~policies.learned.trust.verify_model`), and
    :class:`~policies.learned.trust.UntrustedModelError` is raised when the record is missing
    or differs, unless ``trust`` is true."""
    path = Path(path)
    verify_model(path, trust=trust)
    try:
        import torch
        from sb3_contrib import MaskablePPO
    except ImportError as exc:
        raise ImportError(f"{TRAIN_INSTALL_HINT} ({exc})") from None
    if threads is not None:
        torch.set_num_threads(int(threads))
    return MaskablePPO.load(str(path), device="cpu")


def feature_config_for(model: Any, path: str | os.PathLike[str] | None = None) -> FeatureConfig:
    """The feature config a model was trained with: from the ``.json`` beside its zip when
    there is one, else inferred from its observation and action sizes."""
    if path is not None:
        meta = Path(path).with_suffix(".json")
        found = json.loads(meta.read_text()).get("features") if meta.is_file() else None
        if isinstance(found, dict):
            cfg = FeatureConfig(**found)
            _check_sizes(model, cfg)
            return cfg
    k = int(model.action_space.n) - 1
    rest = int(model.observation_space.shape[0]) - OWN - TASK * k
    if k < 1 or rest < 0 or rest % MATE:
        raise ValueError(f"model spaces {model.observation_space}, {model.action_space} match "
                         "no feature config")
    cfg = FeatureConfig(k_tasks=k, k_mates=rest // MATE)
    _check_sizes(model, cfg)
    return cfg


def _check_sizes(model: Any, cfg: FeatureConfig) -> None:
    if (model.observation_space.shape != (cfg.size,)
            or int(model.action_space.n) != cfg.n_actions):
        raise ValueError(f"model spaces {model.observation_space}, {model.action_space} do "
                         f"not match features {cfg} (size {cfg.size}, {cfg.n_actions} actions)")


class LearnedV1Allocator(SnapshotAllocator):
    """Acts with a trained policy. ``model``: anything with SB3's masked ``predict``
    (default: loaded from ``path``, default the model that ships in
    ``policies/learned/models``);
    ``features``: the feature config (default: the model's). ``deterministic=False`` samples
    the policy instead, from a generator seeded by ``reset``.

    ``conflicts``: ``"env"`` (default): every robot takes its most likely slot and the env
    settles collisions (the losers stay free until the next decision), exactly as in
    training. ``"rebid"`` (deterministic mode with an SB3 policy): each robot's valid slots
    are ranked by the policy's probabilities; when robots pick the same task, the nearest
    keeps it (the env's own rule) and the others move to their next most likely valid slot
    until no two robots claim one task (:func:`rebid`; one BID broadcast per proposal).

    ``stall_guard`` (default ``True``): when the policy waits for every robot while nobody
    holds a task and no task is still to arrive, nothing on the board can change again, so a
    deterministic policy would wait until ``max_time``; the nearest robot-task pair then
    claims, as greedy would (:meth:`_unstall`). Measured on the final code: the shipped model
    stood with all 20 robots free from 53 s to 1800 s on the thesis world ``t06_w08``, 8
    inspections left; ``False`` leaves the policy alone.

    ``trust``: load ``path`` even when its recorded SHA-256 is missing or differs. Loading a
    model unpickles it and can run any code in it; see :func:`load_model`."""

    name = "learned[version=1]"

    def __init__(self, path: str | os.PathLike[str] | None = None,
                 model: Predictor | None = None, features: FeatureConfig | None = None,
                 deterministic: bool = True, threads: int | None = 1,
                 conflicts: str = "env", trust: bool = False, stall_guard: bool = True
                 ) -> None:
        super().__init__()
        if conflicts not in ("rebid", "env"):
            raise ValueError(f"conflicts must be 'rebid' or 'env', got {conflicts!r}")
        if not isinstance(stall_guard, (bool, np.bool_)):
            raise ValueError(f"stall_guard must be True or False, got {stall_guard!r}")
        self.conflicts = conflicts
        self.stall_guard = bool(stall_guard)
        if model is None:
            path = DEFAULT_MODEL if path is None else Path(path)
            model = load_model(path, threads, trust=trust)
            features = features or feature_config_for(model, path)
        self.model = model
        self.path = None if path is None else Path(path)
        self.builder = FeatureBuilder(features or FeatureConfig())
        self.deterministic = deterministic

    def reset(self, team: Any, seed: int | None = None) -> None:
        super().reset(team, seed)
        if not self.deterministic and hasattr(self.model, "set_random_seed"):
            self.model.set_random_seed(0 if seed is None else int(seed))

    def _decide(self, snap: Snapshot) -> Decision:
        agents = snap.agents
        m = len(agents)
        in_play = snap.reported & (snap.board.status <= Status.INSPECTING)
        masks = np.ones((m, snap.eligible.shape[1] + 1), dtype=bool)
        masks[:, 1:] = snap.eligible
        feats = self.builder.build(snap.board, masks, in_play)
        slots = np.zeros(m, dtype=np.int64)
        bids = np.zeros(m, dtype=np.int64)
        choose = np.flatnonzero(feats.masks[:, 1:].any(axis=1))
        probs = self._probabilities(feats.obs[choose], feats.masks[choose]) \
            if len(choose) else None
        if probs is not None:
            xy, txy = snap.board.poses[choose, :2], snap.board.task_xy
            dist = distances(xy, txy)
            slots[choose], bids[choose] = rebid(probs, feats.slots[choose], dist, choose)
        elif len(choose):
            act, _ = self.model.predict(feats.obs[choose], deterministic=self.deterministic,
                                        action_masks=feats.masks[choose])
            slots[choose] = np.asarray(act, dtype=np.int64).reshape(-1)
        env_actions = self.builder.to_env_actions(slots, feats)
        actions = {agents[i]: int(env_actions[i]) for i in np.flatnonzero(env_actions > 0)}
        if not actions and self.stall_guard and len(choose):
            actions = self._unstall(snap, in_play)
        msgs = tuple(Broadcast(agents[i], BID, int(bids[i])) for i in np.flatnonzero(bids > 0))
        msgs += tuple(Broadcast(a, ACCEPT) for a in actions)
        return Decision(actions=actions, messages=snap.performed() + msgs)

    def _unstall(self, snap: Snapshot, in_play: np.ndarray) -> dict[str, int]:
        """The stall guard: when the policy waits everywhere, nobody holds a task and no
        task is still to arrive, the board cannot change again and a deterministic policy
        would wait until ``max_time``; then the nearest (robot, claimable task) pair claims,
        as greedy would (ties: lower robot, then lower task). Otherwise, or when no pair is
        claimable at all (a distributed robot's belief may leave it none), nothing."""
        b = snap.board
        holding = (b.status == Status.ASSIGNED) | (b.status == Status.INSPECTING)
        if b.more_arrivals or (holding & snap.reported).any():
            return {}
        able = snap.eligible & in_play[:, None]
        if not able.any():  # argmin of all-inf would name robot 0 and task 0, masked
            return {}
        dist = np.where(able, distances(b.poses[:, :2], b.task_xy), np.inf)
        r, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
        assignment = np.full(len(snap.agents), -1, dtype=np.int64)
        assignment[r] = j
        return snap.actions(assignment)

    def _probabilities(self, obs: np.ndarray, masks: np.ndarray) -> np.ndarray | None:
        """(c, n_actions) action probabilities of an SB3 policy (masked slots 0), or None
        when rebidding is off or the model has no SB3 policy."""
        policy = getattr(self.model, "policy", None)
        if self.conflicts != "rebid" or not self.deterministic or policy is None:
            return None
        import torch

        with torch.no_grad():
            dist = policy.get_distribution(torch.as_tensor(obs, dtype=torch.float32),
                                           action_masks=masks)
            return dist.distribution.probs.numpy().astype(float)

    def __repr__(self) -> str:
        return f"LearnedV1Allocator(path={str(self.path)!r})" if self.path else \
            "LearnedV1Allocator(model=...)"


def rebid(probs: np.ndarray, slot_tasks: np.ndarray, dist: np.ndarray, robots: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray]:
    """Settle colliding claims before acting (deferred acceptance).

    ``probs`` (c, k + 1) each robot's slot probabilities (0 = wait; masked slots 0),
    ``slot_tasks`` (c, k) the task in each slot (-1 empty), ``dist`` (c, n) robot-task
    distances (m), ``robots`` (c,) robot indices (for ties). Every robot proposes its most
    likely slot still open to it; a task claimed by several goes to the nearest (ties to the
    lower robot index); the others close that slot and propose again. Returns the slots (c,)
    and the proposals (BIDs) each robot made; waiting is always open, so it ends.
    """
    pref = np.where(probs > 0, probs, -1.0)
    pref[:, 0] = np.maximum(probs[:, 0], 0.0)
    choice = pref.argmax(axis=1)
    bids = (choice > 0).astype(np.int64)
    rows = np.arange(len(pref))
    while True:
        task = np.where(choice > 0, slot_tasks[rows, np.maximum(choice - 1, 0)], -1)
        losers = []
        for t in np.unique(task[task >= 0]):
            claim = np.flatnonzero(task == t)
            if len(claim) > 1:
                win = min(claim, key=lambda r, t=t: (dist[r, t], robots[r]))
                losers += [r for r in claim if r != win]
        if not losers:
            return choice, bids
        for r in losers:
            pref[r, choice[r]] = -1.0
            choice[r] = int(pref[r].argmax())
            bids[r] += int(choice[r] > 0)
