"""The second-generation learned allocator's network, evaluated with numpy (no torch needed
to decide): attention over the task set with the robot's own state and its teammates as the
query, teammates pooled as a set, one score per task token and one for waiting.

Shapes (``d`` = :attr:`NetConfig.width`; ``B`` robots deciding, ``n`` task tokens, ``k``
teammate tokens; any ``n`` and ``k``, none of the weights belongs to a slot):

1. ``q = E_own(own)``, ``h_j = E_task(task_j)``, ``g_k = E_mate(mate_k)``: two-layer
   encoders (Linear, ReLU, Linear), (B, d), (B, n, d), (B, k, d).
2. ``c0 = ReLU(W_c0 [q, mean_k g_k, max_k g_k])`` over the valid teammates (zeros if none).
3. ``p = sum_j softmax_j(K h_j . Q c0 / sqrt(d)) V h_j`` over the valid tasks (attention
   pooling with the robot as the query; zeros if none), ``c = ReLU(W_c [c0, p])``.
4. Task scores ``s_j = S2 ReLU(S1 [h_j, c])``, the wait score ``w = A2 ReLU(A1 c)``, the value
   ``v = V2 ReLU(V1 c)``. The action logits are ``[w - b, s_0, ..., s_{n-1}]`` with the
   invalid actions masked out; ``b`` (:attr:`SetNet.wait_bias`, 0 unless the weights file's
   metadata says otherwise) is a decoding constant that the recipe calibrates on its
   validation worlds after training (:mod:`train.recipe`): robots that each decide alone
   wait more, in closed loop, than the planner they imitate.

The parameter names and layouts are those of the torch module that trains it
(:mod:`train.set_policy`: ``weight`` (out, in), ``bias`` (out,)), so a state dict saved as
safetensors (:mod:`policies.learned.weights`) is read here as it is; a test checks that both
give the same logits.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .sets import MATE_FEATURES, OWN_FEATURES, TASK_FEATURES, SetObservation
from .weights import WeightsError, load_weights

__all__ = ["FORMAT", "NetConfig", "SetNet", "param_shapes"]

FORMAT = "mrta-learned-sets-1"  # the metadata "format" of a weights file of this network


@dataclass(frozen=True)
class NetConfig:
    """The network's sizes: ``width`` (d), and the feature counts of the observation's own,
    task and teammate blocks (:mod:`policies.learned.sets`)."""

    width: int = 64
    own: int = len(OWN_FEATURES)
    task: int = len(TASK_FEATURES)
    mate: int = len(MATE_FEATURES)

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


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0, out=x)


class SetNet:
    """The network with fixed weights, on numpy float32 arrays. ``params``: name -> array as
    :func:`param_shapes` says (checked: ValueError naming ``source`` for a missing, extra or
    wrongly shaped tensor)."""

    def __init__(self, cfg: NetConfig, params: dict[str, np.ndarray], source: str = "weights",
                 wait_bias: float = 0.0) -> None:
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
                                             len(MATE_FEATURES)) or cfg.width < 1:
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
        return cls(cfg, dict(tensors), source=str(path), wait_bias=float(bias)), decoded

    def _lin(self, name: str, x: np.ndarray) -> np.ndarray:
        y = x @ self.w[f"{name}.weight"]
        b = self.w.get(f"{name}.bias")
        return y + b if b is not None else y

    def _enc(self, name: str, x: np.ndarray) -> np.ndarray:
        return self._lin(f"{name}.2", _relu(self._lin(f"{name}.0", x)))

    def context(self, obs: SetObservation) -> tuple[np.ndarray, np.ndarray]:
        """The task embeddings ``h`` (B, n, d) and the robot's context ``c`` (B, d)."""
        d = self.cfg.width
        own = np.asarray(obs.own, dtype=np.float32)
        B = len(own)
        q = self._enc("own", own)
        h = self._enc("task", np.asarray(obs.tasks, dtype=np.float32))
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
        tv = np.asarray(obs.task_valid, dtype=bool)
        if h.shape[1]:
            Q = c0 @ self.w["att_q.weight"]
            K = h @ self.w["att_k.weight"]
            V = h @ self.w["att_v.weight"]
            s = np.einsum("bnd,bd->bn", K, Q) / np.float32(np.sqrt(d))
            s = np.where(tv, s, -np.inf)
            top = s.max(axis=1, keepdims=True)
            e = np.where(tv, np.exp(s - np.where(np.isfinite(top), top, 0.0)), 0.0)
            a = e / np.maximum(e.sum(axis=1, keepdims=True), 1e-30)
            p = np.einsum("bn,bnd->bd", a, V)
        else:
            p = np.zeros((B, d), dtype=np.float32)
        c = _relu(self._lin("ctx", np.concatenate([c0, p.astype(np.float32)], axis=1)))
        return h, c

    def logits(self, obs: SetObservation) -> np.ndarray:
        """(B, n + 1) action logits (0 = wait), ``-inf`` where the mask forbids."""
        h, c = self.context(obs)
        B, n = h.shape[:2]
        wait = self._lin("wait.2", _relu(self._lin("wait.0", c))) - np.float32(self.wait_bias)
        if n:
            hc = np.concatenate([h, np.broadcast_to(c[:, None, :], h.shape)], axis=2)
            s = self._lin("score.2", _relu(self._lin("score.0", hc)))[..., 0]
        else:
            s = np.zeros((B, 0), dtype=np.float32)
        out = np.concatenate([wait, s], axis=1).astype(np.float64)
        return np.where(np.asarray(obs.mask, dtype=bool), out, -np.inf)

    def log_probs(self, obs: SetObservation) -> np.ndarray:
        """(B, n + 1) log-probabilities of the valid actions (``-inf`` elsewhere)."""
        z = self.logits(obs)
        top = z.max(axis=1, keepdims=True)
        return z - top - np.log(np.exp(z - top).sum(axis=1, keepdims=True))

    def value(self, obs: SetObservation) -> np.ndarray:
        """(B,) the critic's value estimate."""
        _, c = self.context(obs)
        return self._lin("value.2", _relu(self._lin("value.0", c)))[:, 0]

    def n_params(self) -> int:
        """The number of parameters."""
        return int(sum(v.size for v in self.w.values()))
