"""The set network in torch, and the MaskablePPO policy around it.

:class:`SetNetTorch` is :mod:`policies.learned.net` in torch, parameter for parameter (the
same names and layouts), so that its ``state_dict`` saved as safetensors
(:func:`export_weights`) is what the learned allocator evaluates with numpy. Observations
arrive padded to a fixed count of task and teammate tokens (SB3 needs fixed shapes) with
validity masks; the network attends with those masks, has no per-slot weights, and gives the
same scores for any padding.

:class:`SetPolicy` is sb3-contrib's ``MaskableActorCriticPolicy`` whose features extractor is
the whole network: it outputs ``[logits (n + 1), value]``, the MLP extractor only splits
them, and the action and value nets are identities.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from policies.learned.net import FORMAT, NetConfig, SetNet, mix_dim, param_shapes
from policies.learned.sets import SetObservation
from policies.learned.trust import record_digest
from policies.learned.weights import load_weights, save_weights

__all__ = ["SetExtractor", "SetNetTorch", "SetPolicy", "export_weights", "net_of",
           "numpy_net", "numpy_params", "obs_to_torch"]


def _mlp(n_in: int, d: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, d), nn.ReLU(), nn.Linear(d, n_out))


class _Mix(nn.Module):
    """A task-mixing block (step 2b of :mod:`policies.learned.net`)."""

    def __init__(self, d: int) -> None:
        super().__init__()
        m = mix_dim(d)
        self.q = nn.Linear(d, m, bias=False)
        self.k = nn.Linear(d, m, bias=False)
        self.v = nn.Linear(d, d)

    def forward(self, h: th.Tensor, tv: th.Tensor) -> th.Tensor:
        if not h.shape[1]:
            return h
        s = th.einsum("bim,bjm->bij", self.q(h), self.k(h)) / math.sqrt(self.q.out_features)
        # a large finite fill, not -inf: a batch row without a valid task then gets a finite
        # softmax (zeroed below) and no NaN in the backward pass
        s = s.masked_fill(~tv[:, None, :], -1e9)
        a = th.softmax(s, dim=2)
        a = th.where(tv.any(dim=1)[:, None, None], a, th.zeros_like(a))
        return h + th.relu(self.v(th.einsum("bij,bjd->bid", a, h)))


class SetNetTorch(nn.Module):
    """The set network (see :mod:`policies.learned.net` for the equations)."""

    def __init__(self, cfg: NetConfig | None = None) -> None:
        super().__init__()
        self.cfg = cfg = cfg or NetConfig()
        d = cfg.width
        self.own = _mlp(cfg.own, d, d)
        self.task = _mlp(cfg.task, d, d)
        self.mate = _mlp(cfg.mate, d, d)
        for b in range(cfg.mix):
            setattr(self, f"mix{b}", _Mix(d))
        self.ctx0 = nn.Linear(3 * d, d)
        self.att_q = nn.Linear(d, d, bias=False)
        self.att_k = nn.Linear(d, d, bias=False)
        self.att_v = nn.Linear(d, d, bias=False)
        self.ctx = nn.Linear(2 * d, d)
        self.score = _mlp(2 * d, d, 1)
        self.wait = _mlp(d, d, 1)
        self.value = _mlp(d, d, 1)

    def forward(self, obs: Mapping[str, th.Tensor]) -> tuple[th.Tensor, th.Tensor]:
        """Unmasked logits (B, n + 1) (0 = wait) and values (B,) of a batch: ``own`` (B, 12),
        ``tasks`` (B, n, 15), ``task_valid`` (B, n), ``mates`` (B, k, 8), ``mate_valid``
        (B, k) (masks as 0/1 floats or bools)."""
        d = self.cfg.width
        q = self.own(obs["own"])
        h = self.task(obs["tasks"])
        tv = obs["task_valid"] > 0.5
        mv = obs["mate_valid"] > 0.5
        for b in range(self.cfg.mix):
            h = getattr(self, f"mix{b}")(h, tv)
        B = q.shape[0]
        if obs["mates"].shape[1]:
            g = self.mate(obs["mates"])
            cnt = mv.sum(dim=1, keepdim=True)
            mean = (g * mv[..., None]).sum(dim=1) / cnt.clamp(min=1)
            mx = g.masked_fill(~mv[..., None], -math.inf).max(dim=1).values
            mx = th.where(cnt > 0, mx, th.zeros_like(mx))
        else:
            mean = mx = q.new_zeros((B, d))
        c0 = th.relu(self.ctx0(th.cat([q, mean, mx], dim=1)))
        if h.shape[1]:
            s = (self.att_k(h) * self.att_q(c0)[:, None, :]).sum(-1) / math.sqrt(d)
            s = s.masked_fill(~tv, -math.inf)
            a = th.softmax(s, dim=1)
            a = th.where(tv.any(dim=1, keepdim=True), a, th.zeros_like(a))
            p = (a[..., None] * self.att_v(h)).sum(dim=1)
        else:
            p = q.new_zeros((B, d))
        c = th.relu(self.ctx(th.cat([c0, p], dim=1)))
        wait = self.wait(c)
        scores = self.score(th.cat([h, c[:, None, :].expand(-1, h.shape[1], -1)], dim=2))
        return th.cat([wait, scores[..., 0]], dim=1), self.value(c)[:, 0]


class SetExtractor(BaseFeaturesExtractor):
    """The whole network as SB3's features extractor: ``[logits (n + 1), value]``."""

    def __init__(self, observation_space: spaces.Dict, width: int = 64, mix: int = 0) -> None:
        n = int(observation_space["tasks"].shape[0])
        super().__init__(observation_space, features_dim=n + 2)
        self.net = SetNetTorch(NetConfig(width=width, mix=mix))

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        logits, value = self.net(observations)
        return th.cat([logits, value[:, None]], dim=1)


class _Split(nn.Module):
    """SB3's MLP extractor slot: splits ``[logits, value]`` (no layers)."""

    def __init__(self, features_dim: int) -> None:
        super().__init__()
        self.latent_dim_pi = features_dim - 1
        self.latent_dim_vf = 1

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        return features[:, :-1], features[:, -1:]

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return features[:, :-1]

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return features[:, -1:]


class SetPolicy(MaskableActorCriticPolicy):
    """MaskablePPO's policy over the set network (``width``: its d; ``mix``: its task-mixing
    blocks)."""

    def __init__(self, *args: Any, width: int = 64, mix: int = 0, **kwargs: Any) -> None:
        kwargs["features_extractor_class"] = SetExtractor
        kwargs["features_extractor_kwargs"] = {"width": width, "mix": mix}
        kwargs["net_arch"] = []
        kwargs["ortho_init"] = False
        self.width = width
        self.mix = mix
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = _Split(self.features_dim)

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        self.action_net = nn.Identity()
        self.value_net = nn.Identity()
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["width"] = self.width
        data["mix"] = self.mix
        for key in ("features_extractor_class", "features_extractor_kwargs", "net_arch",
                    "ortho_init"):
            data.pop(key, None)
        return data


def net_of(model: Any) -> SetNetTorch:
    """The :class:`SetNetTorch` inside a MaskablePPO model with :class:`SetPolicy` (or the
    module itself)."""
    if isinstance(model, SetNetTorch):
        return model
    return model.policy.features_extractor.net


def numpy_params(net: SetNetTorch) -> dict[str, np.ndarray]:
    """The parameters as float32 numpy arrays, by the names of
    :func:`policies.learned.net.param_shapes`."""
    out = {k: v.detach().cpu().numpy().astype(np.float32).copy()
           for k, v in net.state_dict().items()}
    want = param_shapes(net.cfg)
    assert set(out) == set(want), sorted(set(out) ^ set(want))
    return out


def export_weights(model: Any, path: str | os.PathLike[str],
                   metadata: Mapping[str, Any] | None = None) -> Path:
    """Save the network's weights as safetensors with their SHA-256 beside them; metadata
    values are stored as JSON. Returns the path."""
    net = net_of(model)
    meta = {"format": FORMAT, "net": json.dumps(net.cfg.as_dict())}
    meta.update({k: json.dumps(v) for k, v in (metadata or {}).items()})
    path = Path(path)
    save_weights(path, numpy_params(net), meta)
    record_digest(path)
    return path


def import_weights(path: str | os.PathLike[str]) -> SetNetTorch:
    """The torch network of a weights file that :func:`export_weights` wrote (its sizes from
    the file's ``net`` metadata); the inverse of :func:`export_weights`. The file is read as
    it is: check it first (:func:`policies.learned.load_net` verifies its hash and shapes)."""
    tensors, meta = load_weights(path)
    net = SetNetTorch(NetConfig(**json.loads(meta["net"])))
    net.load_state_dict({k: th.from_numpy(np.array(v, dtype=np.float32))
                         for k, v in tensors.items()})
    return net


def numpy_net(model: Any) -> SetNet:
    """The numpy network with the current weights (for rollouts of the learned allocator)."""
    net = net_of(model)
    return SetNet(net.cfg, numpy_params(net), source="the training model")


def obs_to_torch(obs: SetObservation | Mapping[str, np.ndarray]) -> dict[str, th.Tensor]:
    """A :class:`~policies.learned.sets.SetObservation` (or the dict of padded arrays) as
    float tensors."""
    get = obs.get if isinstance(obs, Mapping) else (lambda k: getattr(obs, k))
    return {k: th.as_tensor(np.asarray(get(k), dtype=np.float32))
            for k in ("own", "tasks", "task_valid", "mates", "mate_valid")}
