"""The second-generation learned allocator's network, evaluated with numpy (no torch needed
to decide): attention over the task set with the robot's own state and its teammates as the
query, teammates pooled as a set, one score per task token and one for waiting.

Shapes (``d`` = :attr:`NetConfig.width`; ``B`` robots deciding, ``n`` task tokens, ``k``
teammate tokens; any ``n`` and ``k``, none of the weights belongs to a slot):

1. ``q = E_own(own)``, ``h_j = E_task(task_j)``, ``g_k = E_mate(mate_k)``: two-layer
   encoders (Linear, ReLU, Linear), (B, d), (B, n, d), (B, k, d).
2. ``c0 = ReLU(W_c0 [q, mean_k g_k, max_k g_k])`` over the valid teammates (zeros if none).
2b. Optional (``NetConfig.mix`` blocks; 0 by default, and the shipped model has none): the
   task tokens see each other. Per block, with ``m = max(1, d // 4)`` and
   ``a_ij = softmax_j(M_q h_i . M_k h_j / sqrt(m))`` over the valid tasks,
   ``h_i <- h_i + ReLU(M_v sum_j a_ij h_j + b)``: a task's embedding learns what is around
   it (the rest of a route), which the per-task scores below cannot see otherwise. About
   ``1.5 d^2`` more multiply-adds per task token.
3. ``p = sum_j softmax_j(K h_j . Q c0 / sqrt(d)) V h_j`` over the valid tasks (attention
   pooling with the robot as the query; zeros if none), ``c = ReLU(W_c [c0, p])``.
4. Task scores ``s_j = S2 ReLU(S1 [h_j, c])``, the wait score ``w = A2 ReLU(A1 c)``, the value
   ``v = V2 ReLU(V1 c)``. The action logits are ``[w - b, s_0, ..., s_{n-1}]`` with the
   invalid actions masked out; ``b`` (:attr:`SetNet.wait_bias`, 0 unless the weights file's
   metadata says otherwise) is a decoding constant that the recipe calibrates on its
   validation worlds after training (:mod:`train.recipe`): robots that each decide alone
   wait more, in closed loop, than the planner they imitate. That propensity grows with the
   team, so ``b`` may depend on the team size (:meth:`SetNet.bias_for`, from the metadata's
   ``wait_bias_by_team``, calibrated by :mod:`train.wait_bias` on validation worlds at the
   larger team sizes).

The parameter names and layouts are those of the torch module that trains it
(:mod:`train.set_policy`: ``weight`` (out, in), ``bias`` (out,)), so a state dict saved as
safetensors (:mod:`policies.learned.weights`) is read here as it is; a test checks that both
give the same logits. Evaluation regroups the products (``h_j . (K^T Q c0)`` for the
attention scores, ``V sum_j a_j h_j`` for the pooled value, ``S1`` split into its task and
context halves): the same function, about 25% less CPU per decision at 20 x 24, with float32
rounding about 1e-6 away from the direct order. That is enough to flip a contested claim
whose two robots are that close (2 of 688 decisions over 10 kinematic episodes of the
shipped model), so an episode can differ from one decided with the direct order; the same
code and seed still give the same episode bit for bit.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .sets import MATE_FEATURES, OWN_FEATURES, TASK_FEATURES, SetObservation
from .weights import WeightsError, load_weights

__all__ = ["ACTIONS", "FORMAT", "NetConfig", "SetNet", "check_bias_schedule", "mix_dim",
           "param_shapes"]

FORMAT = "mrta-learned-sets-1"  # the metadata "format" of a weights file of this network
# what the action logits stand for (the metadata's "actions"): "claim", a task to claim now or
# waiting; "queue", also a held task to take after its holder (carried out as waiting)
ACTIONS = ("claim", "queue")


@dataclass(frozen=True)
class NetConfig:
    """The network's sizes: ``width`` (d), ``mix`` (the task-mixing blocks, step 2b of the
    module docstring), and the feature counts of the observation's own,
    task and teammate blocks (:mod:`policies.learned.sets`)."""

    width: int = 64
    mix: int = 0
    own: int = len(OWN_FEATURES)
    task: int = len(TASK_FEATURES)
    mate: int = len(MATE_FEATURES)

    def __post_init__(self) -> None:
        sizes = self.as_dict()
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in sizes.values()) \
                or self.width < 1 or self.mix < 0:
            raise ValueError(f"the network's sizes must be whole numbers, width >= 1 and "
                             f"mix >= 0, got {sizes}")

    def as_dict(self) -> dict[str, int]:
        return asdict(self)


def param_shapes(cfg: NetConfig) -> dict[str, tuple[int, ...]]:
    """Every parameter's name and shape."""
    d = cfg.width
    out: dict[str, tuple[int, ...]] = {}

    def linear(name: str, n_in: int, n_out: int, bias: bool = True) -> None:
        out[f"{name}.weight"] = (n_out, n_in)
        if bias:
            out[f"{name}.bias"] = (n_out,)

    for name, n_in in (("own", cfg.own), ("task", cfg.task), ("mate", cfg.mate)):
        linear(f"{name}.0", n_in, d)
        linear(f"{name}.2", d, d)
    for b in range(cfg.mix):
        m = mix_dim(d)
        linear(f"mix{b}.q", d, m, bias=False)
        linear(f"mix{b}.k", d, m, bias=False)
        linear(f"mix{b}.v", d, d)
    linear("ctx0", 3 * d, d)
    for name in ("att_q", "att_k", "att_v"):
        linear(name, d, d, bias=False)
    linear("ctx", 2 * d, d)
    linear("score.0", 2 * d, d)
    linear("score.2", d, 1)
    for name in ("wait", "value"):
        linear(f"{name}.0", d, d)
        linear(f"{name}.2", d, 1)
    return out


def mix_dim(width: int) -> int:
    """The query and key size of a task-mixing block: ``max(1, width // 4)``."""
    return max(1, width // 4)


def _masked_softmax(s: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Softmax of the scores ``s`` over their last axis where ``valid`` (broadcast to ``s``),
    0 elsewhere and all 0 where nothing is valid; float32."""
    s = np.where(valid, s, -np.inf)
    top = s.max(axis=-1, keepdims=True)
    e = np.where(valid, np.exp(s - np.where(np.isfinite(top), top, 0.0)), 0.0)
    return (e / np.maximum(e.sum(axis=-1, keepdims=True), 1e-30)).astype(np.float32)


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0, out=x)


class SetNet:
    """The network with fixed weights, on numpy float32 arrays. ``params``: name -> array as
    :func:`param_shapes` says (checked: ValueError naming ``source`` for a missing, extra or
    wrongly shaped tensor)."""

    def __init__(self, cfg: NetConfig, params: dict[str, np.ndarray], source: str = "weights",
                 wait_bias: float = 0.0,
                 wait_bias_by_team: Sequence[Sequence[float]] = (),
                 actions: str = "claim") -> None:
        want = param_shapes(cfg)
        missing = sorted(set(want) - set(params))
        extra = sorted(set(params) - set(want))
        wrong = sorted(k for k in set(want) & set(params)
                       if tuple(np.shape(params[k])) != want[k])
        if missing or extra or wrong:
            parts = ([f"missing {', '.join(missing)}"] if missing else []) + \
                ([f"unexpected {', '.join(extra)}"] if extra else []) + \
                [f"{k} has shape {list(np.shape(params[k]))}, expected {list(want[k])}"
                 for k in wrong]
            raise WeightsError(f"{source}: the weights do not fit the network {cfg} "
                               f"({'; '.join(parts)})")
        self.cfg = cfg
        if not np.isfinite(wait_bias):
            raise WeightsError(f"{source}: wait_bias must be a finite number, got {wait_bias!r}")
        self.wait_bias = float(wait_bias)
        self.wait_bias_by_team = check_bias_schedule(wait_bias_by_team, source)
        if actions not in ACTIONS:
            raise WeightsError(f"{source}: actions must be one of {ACTIONS}, got {actions!r}")
        self.actions = actions
        # transposed once for x @ W (float32, contiguous)
        self.w = {k: np.ascontiguousarray(np.asarray(v, dtype=np.float32).T)
                  if k.endswith(".weight")
                  else np.asarray(v, dtype=np.float32) for k, v in params.items()}

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> tuple[SetNet, dict[str, Any]]:
        """The network of a weights file (:mod:`policies.learned.weights`) and its metadata
        (the ``"net"`` config, ``"format"`` and whatever training recorded, JSON-decoded
        where it is JSON). WeightsError naming the file for a file of another format or
        shape."""
        path = Path(path)
        tensors, meta = load_weights(path)
        if meta.get("format") != FORMAT:
            raise WeightsError(f"{path}: not a weights file of this network (format "
                               f"{meta.get('format')!r}, expected {FORMAT!r})")
        try:
            cfg = NetConfig(**json.loads(meta["net"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise WeightsError(f"{path}: no valid network config in its metadata ({exc})") \
                from None
        if (cfg.own, cfg.task, cfg.mate) != (len(OWN_FEATURES), len(TASK_FEATURES),
                                             len(MATE_FEATURES)):
            raise WeightsError(f"{path}: the network {cfg} does not read this observation "
                               f"({len(OWN_FEATURES)} own, {len(TASK_FEATURES)} task and "
                               f"{len(MATE_FEATURES)} teammate features)")
        decoded: dict[str, Any] = {}
        for k, v in meta.items():
            try:
                decoded[k] = json.loads(v)
            except json.JSONDecodeError:
                decoded[k] = v
        bias = decoded.get("wait_bias", 0.0)
        if isinstance(bias, bool) or not isinstance(bias, (int, float)):
            raise WeightsError(f"{path}: wait_bias in its metadata is not a number: {bias!r}")
        return cls(cfg, dict(tensors), source=str(path), wait_bias=float(bias),
                   wait_bias_by_team=decoded.get("wait_bias_by_team", ()),
                   actions=decoded.get("actions", "claim")), decoded

    @property
    def queue(self) -> bool:
        """Whether the network scores queue actions (``actions="queue"``: its observations'
        masks allow held tasks, :func:`~policies.learned.sets.build_sets`)."""
        return self.actions == "queue"

    def bias_for(self, team: int | None) -> float:
        """The wait bias for a team of ``team`` robots: :attr:`wait_bias` without a schedule
        (or ``team`` None); else the schedule's ``(robots, bias)`` points, the end values
        beyond them and linear in log(robots) between them."""
        points = self.wait_bias_by_team
        if not points or team is None:
            return self.wait_bias
        sizes = [p[0] for p in points]
        if team <= sizes[0]:
            return points[0][1]
        if team >= sizes[-1]:
            return points[-1][1]
        k = next(i for i, size in enumerate(sizes) if size > team)
        (r0, b0), (r1, b1) = points[k - 1], points[k]
        f = (math.log(team) - math.log(r0)) / (math.log(r1) - math.log(r0))
        return float(b0 + f * (b1 - b0))

    def _lin(self, name: str, x: np.ndarray) -> np.ndarray:
        w = self.w[f"{name}.weight"]
        if x.ndim > 2:  # one 2-D product: numpy's stacked matmul is ~50x slower here
            y = (np.ascontiguousarray(x).reshape(-1, x.shape[-1]) @ w) \
                .reshape(x.shape[:-1] + (w.shape[1],))
        else:
            y = x @ w
        b = self.w.get(f"{name}.bias")
        return y + b if b is not None else y

    def _enc(self, name: str, x: np.ndarray) -> np.ndarray:
        return self._lin(f"{name}.2", _relu(self._lin(f"{name}.0", x)))

    def _mix(self, b: int, h: np.ndarray, tv: np.ndarray) -> np.ndarray:
        """Task-mixing block ``b`` (step 2b) on the task embeddings ``h`` (B, n, d)."""
        if not h.shape[1]:
            return h
        m = self.w[f"mix{b}.q.weight"].shape[1]
        qk = self._lin(f"mix{b}.q", h)
        kk = self._lin(f"mix{b}.k", h)
        s = np.einsum("bim,bjm->bij", qk, kk) / np.float32(np.sqrt(m))
        a = _masked_softmax(s, tv[:, None, :])
        return h + _relu(self._lin(f"mix{b}.v", np.einsum("bij,bjd->bid", a, h)))

    def context(self, obs: SetObservation) -> tuple[np.ndarray, np.ndarray]:
        """The task embeddings ``h`` (B, n, d) and the robot's context ``c`` (B, d)."""
        d = self.cfg.width
        own = np.asarray(obs.own, dtype=np.float32)
        B = len(own)
        q = self._enc("own", own)
        h = self._enc("task", np.asarray(obs.tasks, dtype=np.float32))
        tv = np.asarray(obs.task_valid, dtype=bool)
        for b in range(self.cfg.mix):
            h = self._mix(b, h, tv)
        mv = np.asarray(obs.mate_valid, dtype=bool)
        if obs.mates.shape[1]:
            g = self._enc("mate", np.asarray(obs.mates, dtype=np.float32))
            cnt = mv.sum(axis=1, keepdims=True)
            mean = (g * mv[..., None]).sum(axis=1) / np.maximum(cnt, 1)
            mx = np.where(mv[..., None], g, -np.inf).max(axis=1)
            mx = np.where(cnt > 0, mx, 0.0)
        else:
            mean = mx = np.zeros((B, d), dtype=np.float32)
        c0 = _relu(self._lin("ctx0", np.concatenate([q, mean, mx], axis=1)))
        if h.shape[1]:
            # K h_j . Q c0 = h_j . (K^T Q c0) and sum_j a_j V h_j = V sum_j a_j h_j: the
            # same numbers without the (B, n, d) keys and values
            Q = c0 @ self.w["att_q.weight"]
            s = np.einsum("bnd,bd->bn", h, Q @ self.w["att_k.weight"].T) / np.float32(np.sqrt(d))
            a = _masked_softmax(s, tv)
            p = np.einsum("bn,bnd->bd", a, h) @ self.w["att_v.weight"]
        else:
            p = np.zeros((B, d), dtype=np.float32)
        c = _relu(self._lin("ctx", np.concatenate([c0, p.astype(np.float32)], axis=1)))
        return h, c

    def logits(self, obs: SetObservation, wait_bias: float | None = None) -> np.ndarray:
        """(B, n + 1) action logits (0 = wait), ``-inf`` where the mask forbids; ``wait_bias``
        subtracted from the wait logit (None: :attr:`wait_bias`)."""
        h, c = self.context(obs)
        B, n = h.shape[:2]
        b = self.wait_bias if wait_bias is None else wait_bias
        wait = self._lin("wait.2", _relu(self._lin("wait.0", c))) - np.float32(b)
        if n:
            # S1 [h_j, c] = S1_h h_j + S1_c c: the context's part once per robot
            w1 = self.w["score.0.weight"]
            d = h.shape[2]
            hidden = (h.reshape(-1, d) @ w1[:d]).reshape(B, n, -1)
            hidden += (c @ w1[d:] + self.w["score.0.bias"])[:, None, :]
            s = self._lin("score.2", _relu(hidden))[..., 0]
        else:
            s = np.zeros((B, 0), dtype=np.float32)
        out = np.concatenate([wait, s], axis=1).astype(np.float64)
        return np.where(np.asarray(obs.mask, dtype=bool), out, -np.inf)

    def log_probs(self, obs: SetObservation, wait_bias: float | None = None) -> np.ndarray:
        """(B, n + 1) log-probabilities of the valid actions (``-inf`` elsewhere), decoded
        with ``wait_bias`` (None: :attr:`wait_bias`)."""
        z = self.logits(obs, wait_bias)
        top = z.max(axis=1, keepdims=True)
        return z - top - np.log(np.exp(z - top).sum(axis=1, keepdims=True))

    def value(self, obs: SetObservation) -> np.ndarray:
        """(B,) the critic's value estimate."""
        _, c = self.context(obs)
        return self._lin("value.2", _relu(self._lin("value.0", c)))[:, 0]

    def n_params(self) -> int:
        """The number of parameters."""
        return int(sum(v.size for v in self.w.values()))


def check_bias_schedule(points: Any, source: str = "weights"
                        ) -> tuple[tuple[int, float], ...]:
    """A ``wait_bias_by_team`` schedule as ``((robots, bias), ...)``: whole team sizes >= 1,
    strictly increasing, with finite biases (WeightsError naming ``source`` otherwise)."""
    try:
        out = tuple((p[0], p[1]) for p in points)
    except (TypeError, IndexError, KeyError):
        raise WeightsError(f"{source}: wait_bias_by_team must be a list of [robots, bias] "
                           f"pairs, got {points!r}") from None
    for robots, bias in out:
        if isinstance(robots, bool) or not isinstance(robots, int) or robots < 1 \
                or isinstance(bias, bool) or not isinstance(bias, (int, float)) \
                or not math.isfinite(bias):
            raise WeightsError(f"{source}: wait_bias_by_team needs [robots >= 1 (whole), "
                               f"finite bias] pairs, got {[robots, bias]!r}")
    if any(a[0] >= b[0] for a, b in zip(out, out[1:])):
        raise WeightsError(f"{source}: wait_bias_by_team's team sizes must increase, got "
                           f"{[p[0] for p in out]}")
    return tuple((int(r), float(b)) for r, b in out)
