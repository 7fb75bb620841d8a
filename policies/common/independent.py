"""Allocators whose robots need no negotiation: each free robot picks by its own belief and
claims at once (its robot broadcasts ``ACCEPT``); ``random`` runs this way in
``coordination="distributed"``. Two robots may pick one task (a conflict)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .protocol import RobotAct, RobotProtocol, RobotView

__all__ = ["IndependentRobot"]

Chooser = Callable[[RobotView, np.random.Generator], int]


class IndependentRobot(RobotProtocol):
    """Claims ``choose(view, rng)`` (a task id or -1) whenever free with something to claim."""

    def __init__(self, index: int, m: int, rng: np.random.Generator, choose: Chooser) -> None:
        super().__init__(index, m, rng)
        self.choose = choose

    def window_budget(self, n: int) -> int:
        """None: it sends no message of its own (its robot's ACCEPT is the system's)."""
        return 0

    def act(self, view: RobotView) -> RobotAct:
        if not view.free or not view.mask.any():
            return RobotAct()
        task = int(self.choose(view, self.rng))
        return RobotAct(claim=task if task >= 0 and view.mask[task] else -1)
