"""Checking what an allocator or learner hands the env as an action (the PettingZoo layer)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["wheel_action"]


def wheel_action(agent: str, action: Any, top: float) -> np.ndarray:
    """A wheels-mode action as a (2,) float array of left and right rim speeds (m/s).

    ``action`` must be two real numbers (a list, tuple or numpy array of ints or floats) that
    are finite and within ``top`` (m/s, ``robot.max_wheel_speed``); anything else (strings,
    complex numbers, booleans, mappings, other shapes) raises ``ValueError`` naming ``agent``.
    """
    if isinstance(action, (str, bytes)) or not isinstance(action, (list, tuple, np.ndarray)):
        raise ValueError(f"wheel action for {agent} must be two numbers (left, right) in m/s, "
                         f"got {action!r}")
    raw = np.asarray(action, dtype=object if not isinstance(action, np.ndarray) else None)
    if raw.shape != (2,):
        raise ValueError(f"wheel action for {agent} must have shape (2,), got {raw.shape}")
    kinds = {np.asarray(v).dtype.kind for v in raw}
    if not kinds <= {"i", "u", "f"} or any(np.ndim(v) for v in raw):
        raise ValueError(f"wheel action for {agent} must be two real numbers (left, right) in "
                         f"m/s, got {action!r}")
    a = raw.astype(float)
    if not np.isfinite(a).all():
        raise ValueError(f"wheel action for {agent} is not finite: {a.tolist()}")
    if (np.abs(a) > top + 1e-6).any():
        raise ValueError(f"wheel action for {agent} {a.tolist()} exceeds the wheel speed "
                         f"limit of {top} m/s")
    return a
