"""Helpers of the learned allocator's tests: a network with random weights (numpy only)."""

from __future__ import annotations

import numpy as np

from policies.learned import NetConfig, SetNet
from policies.learned.net import param_shapes


def random_net(seed: int = 0, width: int = 16, actions: str = "claim") -> SetNet:
    """A :class:`SetNet` with random weights (no torch needed); ``actions`` as the weights
    file's metadata says (``"queue"``: it scores held tasks too)."""
    rng = np.random.default_rng(seed)
    cfg = NetConfig(width=width)
    params = {k: rng.normal(0.0, 0.5, s).astype(np.float32)
              for k, s in param_shapes(cfg).items()}
    return SetNet(cfg, params, actions=actions)
