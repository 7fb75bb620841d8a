"""Random claims in the distributed mode: each free robot claims, alone, a task drawn
uniformly among those it may claim by its belief (:class:`~policies.common.independent.
IndependentRobot`)."""

from __future__ import annotations

import numpy as np

from ..common.independent import IndependentRobot
from ..common.protocol import RobotView
from ..interface import TeamSpec

__all__ = ["random_choice", "random_robot"]


def random_choice(view: RobotView, rng: np.random.Generator) -> int:
    """A task drawn uniformly among those the robot may claim."""
    return int(rng.choice(np.flatnonzero(view.mask)))


def random_robot(allocator: object, index: int, team: TeamSpec, rng: np.random.Generator
                 ) -> IndependentRobot:
    """Robot ``index``'s protocol: it claims a random task it may claim, alone."""
    return IndependentRobot(index, len(team.agents), rng, random_choice)
