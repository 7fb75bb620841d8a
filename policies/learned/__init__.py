"""The learned allocator (the plug-in): a set network trained with :mod:`train` decides for
every robot from what that robot knows (version 2, the default: numpy alone, safetensors
weights, in both coordination modes), or the first-generation MaskablePPO model
(``learned[version=1]``: torch and stable-baselines3, a pickled zip checked against its
recorded SHA-256, ideal mode only). See :mod:`policies.learned.allocator`."""

from ..common.messages import BID
from ..spec import AllocatorSpec, Style
from .allocator import DEFAULT_WEIGHTS, VERSIONS, LearnedAllocator, chain_claims, load_net
from .net import NetConfig, SetNet
from .robot import LearnedRobot, learned_robot
from .sets import SetObservation, build_sets
from .v1 import (
    DEFAULT_MODEL,
    MODELS_DIR,
    TRAIN_INSTALL_HINT,
    LearnedV1Allocator,
    feature_config_for,
    load_model,
    rebid,
)
from .weights import WeightsError, load_weights, save_weights

__all__ = ["DEFAULT_MODEL", "DEFAULT_WEIGHTS", "MODELS_DIR", "SPEC", "TRAIN_INSTALL_HINT",
           "VERSIONS", "LearnedAllocator", "LearnedRobot", "LearnedV1Allocator", "NetConfig",
           "SetNet", "SetObservation", "WeightsError", "build_sets", "chain_claims",
           "feature_config_for", "learned_robot", "load_model", "load_net", "load_weights",
           "rebid", "save_weights"]

SPEC = AllocatorSpec(
    name="learned", kind="learned",
    summary="a trained set network, per robot (learned[version=1]: the MaskablePPO model)",
    build=LearnedAllocator, robot=learned_robot, messages=(BID,), retire="when_useless",
    style=Style("learned", "learned policy (RL)", "#000000", "*"),
)
