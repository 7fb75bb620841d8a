"""The subsumption motion controller (thesis 4.1, Figure 4.3) and its assembly.

Four layers, each a small class with a ``name`` and ``propose(perception) -> Proposal`` (a
twist for some robots, or nothing), and an arbiter that picks by priority: the bumper reflex
(contact now) overrides collision prediction, which overrides Braitenberg obstacle
avoidance, which overrides goal seeking; robots that no layer drives stand still.
:class:`Pilot` sets each robot's goal (its task, or a parking spot) and runs the layers.
"""

from .arbiter import STOP, Layer, Subsumption
from .avoidance import BraitenbergAvoidance
from .bumper import BumperReflex
from .goal import GoalSeeking
from .perception import Perception, Proposal, Senses
from .pilot import Pilot
from .prediction import CollisionPrediction

__all__ = [
    "STOP",
    "BraitenbergAvoidance",
    "BumperReflex",
    "CollisionPrediction",
    "GoalSeeking",
    "Layer",
    "Perception",
    "Pilot",
    "Proposal",
    "Senses",
    "Subsumption",
]
