"""The learned allocator: a trained set network (:mod:`policies.learned.net`) decides for every
robot from what that robot knows; the first-generation model stays as ``version=1``.

>>> import policies
>>> allocator = policies.make_allocator("learned")  # the model that ships, doctest: +SKIP
>>> allocator = policies.make_allocator("learned", path="runs/x/best.safetensors")  # +SKIP
>>> allocator = policies.make_allocator("learned[version=1]")  # the 82-feature MaskablePPO

**Version 2** (default; ``.safetensors`` weights): at each decision every free robot in play
with something to claim builds its set observation (:mod:`policies.learned.sets`: its own
state, every task on the board, every teammate) and the network scores waiting and each task
it may claim; numpy alone evaluates it (no torch, no pickle: the weights are a safetensors
file, :mod:`policies.learned.weights`). Deterministic by default: each robot proposes its
most likely action; when several propose one task the one whose log-probability for it is
highest keeps it (ties to the lower index) and the others propose their next most likely
action, until no two robots claim one task (one BID per proposal, one ACCEPT per claim, one
PERFORMED per inspection). A network trained with **queue actions** (its weights file's
metadata says ``"actions": "queue"``, :attr:`~policies.learned.net.SetNet.queue`; the shipped
model is one) may also pick a task a teammate holds, "my next task, after its holder": the
robot waits, and in the chain such a pick ends its walk like waiting does. The distributed
mode runs the same rule over the radio, robot by robot from its own belief
(:mod:`policies.learned.robot`). ``deterministic=False`` samples
each robot's action from the policy (seeded by ``reset``) and leaves collisions to the env
(the nearest robot wins), as in PPO training.

**The endgame rule** (``retire_idle``, default on; ideal mode): once no more tasks will
arrive, a free robot that claims nothing and is not queued for a held task leaves play when
the team can spare it (:mod:`policies.learned.endgame`: every task keeps enough robots, more
free robots stay than inspections nobody holds, and no task has it among its nearest), as the
teacher retires a robot whose plan is empty. In physics a retired robot is lifted off the
floor, so the others no longer drive around it (thesis grid, physics: 1.111x lookahead with
``retire_idle=False``, 1.084x with the rule). ``retire_idle=False`` retires only the useless
robots. The distributed robots retire only when useless.

**Version 1** (``.zip``): the MaskablePPO model of :mod:`policies.learned.v1`; loading it
unpickles it, so its recorded SHA-256 must match (``trust=True`` skips that).

A weights file is checked before use: a recorded SHA-256 beside it (``<file>.sha256``) must
match (a tampered file is refused, :class:`~policies.learned.trust.UntrustedModelError`); a
malformed file, or weights of another shape, raise
:class:`~policies.learned.weights.WeightsError`, both naming the file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision, TeamSpec
from .endgame import queued_rows, spare_robots
from .net import SetNet
from .sets import build_sets
from .trust import verify_model
from .v1 import MODELS_DIR, LearnedV1Allocator

__all__ = ["DEFAULT_WEIGHTS", "VERSIONS", "LearnedAllocator", "chain_claims", "load_net"]

DEFAULT_WEIGHTS = MODELS_DIR / "learned_v2.safetensors"  # the model that ships
VERSIONS = (1, 2)


def load_net(path: str | os.PathLike[str], trust: bool = False) -> tuple[SetNet, dict[str, Any]]:
    """The set network of a weights file and its metadata, after checking the file's recorded
    SHA-256 when one is beside it (``trust`` skips that check; nothing in such a file can run
    code, so a file without a record loads)."""
    path = Path(path)
    verify_model(path, trust=trust)
    return SetNet.load(path)


def chain_claims(logp: np.ndarray, stop: np.ndarray | None = None,
                 near: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Settle the robots' proposals: ``logp`` (r, n + 1) log-probabilities (0 = wait,
    ``-inf`` invalid). Each robot proposes its most likely open action; a task proposed by
    several goes to the highest log-probability (ties: the nearer robot by ``near`` (r, n),
    the robots' distances to the tasks in m, when given; then the lower row) and the others
    close it and propose again; waiting never conflicts. (A robot whose only valid action is
    one task has log-probability 0 for it whatever its distance: such ties are common at the
    end of an episode, when waiting is no longer allowed.) (Robot-proposing deferred acceptance:
    each robot walks down its own preference list until a task keeps it or it reaches
    waiting; at most r x n proposals.) ``stop`` (r, n + 1) bool, optional: actions that end
    a robot's walk as waiting, like waiting itself (the queue actions of
    :mod:`policies.learned.sets`: a robot whose next preference is a held task waits for it).
    Returns the actions (r,) (0 = wait, ``j + 1`` = task j) and each robot's count of
    proposals of a task (BIDs)."""
    pref = np.asarray(logp, dtype=float)
    r = len(pref)
    choice = np.zeros(r, dtype=np.int64)
    bids = np.zeros(r, dtype=np.int64)
    if r == 0 or pref.shape[1] <= 1:
        return choice, bids
    # each robot's actions, most likely first (stable: ties to the lower action), up to
    # waiting or the first invalid one
    order = np.argsort(-pref, axis=1, kind="stable")
    ranked = np.take_along_axis(pref, order, axis=1)
    holder: dict[int, int] = {}  # task -> the robot it keeps
    nxt = np.zeros(r, dtype=np.int64)
    queue = list(range(r))
    while queue:
        i = queue.pop()
        while True:
            k = int(nxt[i])
            if k >= order.shape[1] or not np.isfinite(ranked[i, k]) or order[i, k] == 0 \
                    or (stop is not None and stop[i, order[i, k]]):
                choice[i] = 0  # waiting (or nothing left, or a queue action)
                break
            a = int(order[i, k])
            nxt[i] = k + 1
            bids[i] += 1
            held = holder.get(a)
            if held is None:
                holder[a], choice[i] = i, a
                break
            gap_i = 0.0 if near is None else -float(near[i, a - 1])
            gap_h = 0.0 if near is None else -float(near[held, a - 1])
            if (pref[i, a], gap_i, -i) > (pref[held, a], gap_h, -held):  # i is surer
                holder[a], choice[i] = i, a
                choice[held] = 0
                queue.append(held)
                break
    return choice, bids


class LearnedAllocator(SnapshotAllocator):
    """The learned allocator (see the module docstring). ``path``: a ``.safetensors`` file
    (version 2) or a ``.zip`` (version 1); ``version``: 1 or 2 (default: from ``path``, else
    2), which picks the shipped model when ``path`` is None; ``model``: version 2, a
    :class:`~policies.learned.net.SetNet` to use instead of a file (training does);
    version 1, anything with SB3's masked ``predict``. ``deterministic``: see above.
    ``trust``: skip the recorded-hash check. ``wait_bias``: version 2, the decoding constant
    subtracted from the wait logit (None, the default: the model's own, for the team's size:
    :meth:`~policies.learned.net.SetNet.bias_for`). ``features``, ``threads``,
    ``conflicts``, ``stall_guard``: version 1 only
    (:class:`~policies.learned.v1.LearnedV1Allocator`). ``retire_idle``: version 2, the
    endgame rule (None, the default: on; False: off; see above)."""

    name = "learned"

    def __init__(self, path: str | os.PathLike[str] | None = None, version: int | None = None,
                 model: Any = None, deterministic: bool = True, trust: bool = False,
                 wait_bias: float | None = None, features: Any = None,
                 threads: int | None = 1, conflicts: str = "env",
                 stall_guard: bool = True, retire_idle: bool | None = None) -> None:
        super().__init__()
        if version is None:
            version = 1 if path is not None and Path(path).suffix == ".zip" else 2
        if version not in VERSIONS or isinstance(version, bool):
            raise ValueError(f"learned: version must be one of {VERSIONS}, got {version!r}")
        if not isinstance(deterministic, (bool, np.bool_)):
            raise ValueError(f"learned: deterministic must be True or False, got "
                             f"{deterministic!r}")
        if wait_bias is not None and (isinstance(wait_bias, bool)
                                      or not isinstance(wait_bias, (int, float))
                                      or not math.isfinite(wait_bias)):
            raise ValueError(f"learned: wait_bias must be a finite number or None, got "
                             f"{wait_bias!r}")
        if wait_bias is not None and version == 1:
            raise ValueError("learned: wait_bias is a version 2 option (the set network's "
                             "decoding constant)")
        if retire_idle is not None and not isinstance(retire_idle, (bool, np.bool_)):
            raise ValueError(f"learned: retire_idle must be True or False, got "
                             f"{retire_idle!r}")
        if retire_idle is not None and version == 1:
            raise ValueError("learned: retire_idle is a version 2 option (the set network's "
                             "endgame rule)")
        # version 2's endgame rule (policies.learned.endgame), on unless switched off
        self.retire_idle = version == 2 and retire_idle is not False
        self.version = int(version)
        self.deterministic = bool(deterministic)
        self.wait_bias = None if wait_bias is None else float(wait_bias)
        self.bias = 0.0  # the wait bias in use, set at reset for the team's size
        self.v1: LearnedV1Allocator | None = None
        self.net: SetNet | None = None
        self.meta: dict[str, Any] = {}
        self.path = None if path is None else Path(path)
        if self.version == 1:
            self.v1 = LearnedV1Allocator(path=path, model=model, features=features,
                                         deterministic=deterministic, threads=threads,
                                         conflicts=conflicts, trust=trust,
                                         stall_guard=stall_guard)
            return
        if isinstance(model, SetNet):
            self.net = model
        elif model is not None:
            raise TypeError(f"learned version 2: model must be a SetNet, got "
                            f"{type(model).__name__}")
        else:
            self.path = DEFAULT_WEIGHTS if path is None else Path(path)
            self.net, self.meta = load_net(self.path, trust=trust)

    # ------------------------------------------------------------ the one-method interface
    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        super().reset(team, seed)
        if self.v1 is not None:
            self.v1.reset(team, seed)
        else:
            self.bias = self.bias_for(len(team.agents))

    def bias_for(self, team: int) -> float:
        """The wait bias (version 2) for a team of ``team`` robots: the ``wait_bias`` option
        when given, else the model's (:meth:`~policies.learned.net.SetNet.bias_for`)."""
        assert self.net is not None
        return self.net.bias_for(team) if self.wait_bias is None else self.wait_bias

    def decide(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> Decision:
        if self.v1 is not None:
            return self.v1.decide(observations, infos)
        return super().decide(observations, infos)

    def stats(self) -> dict[str, float | int]:
        return self.v1.stats() if self.v1 is not None else super().stats()

    def _decide(self, snap: Snapshot) -> Decision:
        assert self.net is not None
        m = len(snap.agents)
        assignment = np.full(m, -1, dtype=np.int64)
        bids = np.zeros(m, dtype=np.int64)
        queued = np.zeros(m, dtype=bool)  # robots waiting for a held task (a queue action)
        rows = np.flatnonzero(snap.free & snap.reported & snap.eligible.any(axis=1))
        endgame = self.retire_idle and not snap.board.more_arrivals \
            and snap.board.gain is None
        if len(rows):
            queue = self.net.queue
            obs = build_sets(snap.board, snap.eligible[rows], rows, queue=queue)
            logp = self.net.log_probs(obs, self.bias)
            stop = None
            if queue:  # a queue action (a held task) is carried out as waiting
                stop = np.zeros(logp.shape, dtype=bool)
                stop[:, 1:] = ~snap.eligible[rows]
            if self.deterministic:
                act, bids[rows] = chain_claims(logp, stop, snap.dist[rows])
                if endgame:
                    queued[rows] = queued_rows(logp, act, stop)
            else:
                p = np.exp(logp)
                u = self.rng.random((len(rows), 1))
                act = (p.cumsum(axis=1) < u * p.sum(axis=1, keepdims=True)).sum(axis=1)
                act = np.minimum(act, p.shape[1] - 1)
                if stop is not None:
                    queued[rows] = stop[np.arange(len(act)), act]
                    act = np.where(queued[rows], 0, act)
                bids[rows] = act > 0
            assignment[rows] = act - 1
        decision = snap.decision(assignment, bids)
        if not endgame:
            return decision
        candidates = np.flatnonzero(snap.free & snap.reported & (assignment < 0) & ~queued)
        spare = spare_robots(snap.board, candidates, assignment, snap.dist)
        if not len(spare):
            return decision
        return replace(decision, retire=decision.retire
                       + tuple(snap.agents[r] for r in spare.tolist()))

    def __repr__(self) -> str:
        if self.v1 is not None:
            return repr(self.v1)
        where = f"path={str(self.path)!r}" if self.path else "model=..."
        off = "" if self.retire_idle else ", retire_idle=False"
        return f"LearnedAllocator({where}, deterministic={self.deterministic}{off})"
