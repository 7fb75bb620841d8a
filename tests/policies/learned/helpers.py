"""Helpers of the learned allocator's tests: a network with random weights (numpy only)."""

from __future__ import annotations

import numpy as np

from policies.learned import NetConfig, SetNet
from policies.learned.net import param_shapes
from policies.learned.sets import MATE_FEATURES, OWN_FEATURES, TASK_FEATURES, SetObservation


def random_net(seed: int = 0, width: int = 16, actions: str = "claim", mix: int = 0) -> SetNet:
    """A :class:`SetNet` with random weights (no torch needed); ``actions`` as the weights
    file's metadata says (``"queue"``: it scores held tasks too); ``mix`` task-mixing
    blocks."""
    rng = np.random.default_rng(seed)
    cfg = NetConfig(width=width, mix=mix)
    params = {k: rng.normal(0.0, 0.5, s).astype(np.float32)
              for k, s in param_shapes(cfg).items()}
    return SetNet(cfg, params, actions=actions)


def random_sets(seed: int = 0, robots: int = 3, tasks: int = 5, mates: int = 2
                ) -> SetObservation:
    """Random observations of ``robots`` deciding robots (the last task of each off the
    board, every action valid but that one)."""
    rng = np.random.default_rng(seed)
    valid = np.ones((robots, tasks), dtype=bool)
    valid[:, -1] = False
    mask = np.concatenate([np.ones((robots, 1), dtype=bool), valid], axis=1)
    f32 = np.float32
    return SetObservation(
        own=rng.normal(size=(robots, len(OWN_FEATURES))).astype(f32),
        tasks=rng.normal(size=(robots, tasks, len(TASK_FEATURES))).astype(f32),
        task_valid=valid, mates=rng.normal(size=(robots, mates, len(MATE_FEATURES))).astype(f32),
        mate_valid=np.ones((robots, mates), dtype=bool), mask=mask)
