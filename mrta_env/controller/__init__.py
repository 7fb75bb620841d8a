"""The subsumption motion controller (thesis 4.1, Figure 4.3).

Four layers, each a small class that proposes wheel speeds for some robots or nothing, and
an arbiter that picks by priority: the bumper reflex (contact now) overrides collision
prediction, which overrides Braitenberg obstacle avoidance, which overrides goal seeking;
robots that no layer drives stand still.
"""

from .arbiter import LAYER_NAMES, Subsumption
from .avoidance import BraitenbergAvoidance
from .base import Proposal
from .bumper import BumperReflex
from .goal import GoalSeeking
from .prediction import CollisionPrediction

__all__ = [
    "LAYER_NAMES",
    "BraitenbergAvoidance",
    "BumperReflex",
    "CollisionPrediction",
    "GoalSeeking",
    "Proposal",
    "Subsumption",
]
