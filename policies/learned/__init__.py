"""The learned allocator: a MaskablePPO policy trained with :mod:`train` acts for every robot
(the plug-in). torch and stable-baselines3 are imported only when a model is loaded
(:data:`TRAIN_INSTALL_HINT` says how to install them); a model file is checked against its
recorded SHA-256 before it is unpickled (:mod:`policies.learned.trust`). It runs with
``coordination="ideal"`` only."""

from ..spec import AllocatorSpec, Style
from .allocator import (
    DEFAULT_MODEL,
    MODELS_DIR,
    TRAIN_INSTALL_HINT,
    LearnedAllocator,
    feature_config_for,
    load_model,
    rebid,
)

__all__ = ["DEFAULT_MODEL", "MODELS_DIR", "SPEC", "TRAIN_INSTALL_HINT", "LearnedAllocator",
           "feature_config_for", "load_model", "rebid"]

SPEC = AllocatorSpec(
    name="learned", kind="learned", summary="a trained MaskablePPO policy (needs the train extra)",
    build=LearnedAllocator, robot=None, retire="when_useless",
    style=Style("learned", "learned policy (RL)", "#000000", "*"),
)
