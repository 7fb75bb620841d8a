"""What a controller layer returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles (rad) into [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


@dataclass
class Proposal:
    """Wheel rim speeds (m/s) for every robot, and which robots the layer wants to drive."""

    left: np.ndarray
    right: np.ndarray
    active: np.ndarray

    @classmethod
    def idle(cls, m: int) -> Proposal:
        return cls(np.zeros(m), np.zeros(m), np.zeros(m, dtype=bool))
