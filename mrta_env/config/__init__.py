"""Configuration: frozen dataclasses that validate themselves, and a strict builder.

Imports nothing of the rest of mrta (no pymunk, no files): every other layer may import it.
SI units everywhere (metres, seconds, radians, kilograms).

| module | holds |
|--------|-------|
| ``episode`` | :class:`EnvConfig` (everything that defines an episode), :func:`make_config` |
| ``arena`` | :class:`ArenaConfig`, :class:`Obstacle` |
| ``robot`` | :class:`RobotConfig` (body, drive, energy), :class:`SensorConfig` |
| ``controller`` | :class:`ControllerConfig` (subsumption gains) |
| ``radio`` | :class:`RadioConfig` |
| ``team`` | :class:`TeamConfig` (per-robot top speeds and sensor types), :data:`SENSOR_TYPES` |
| ``tasks`` | :class:`TaskSpec`, :class:`ArrivalConfig`, :class:`InspectionConfig`,
  :class:`DeadlineConfig`, :class:`DiscoveryConfig`, the objectives |
| ``rewards`` | :class:`RewardConfig` |
| ``observation`` | :class:`ObservationBounds`, :class:`FeatureConfig` |
| ``motion`` | the registry of motion models by name; :class:`KinematicConfig` |
| ``coordination`` | :class:`DistributedConfig`, :class:`FaultConfig` |
| ``checks`` | :class:`ConfigError` and the validators |
"""

from .arena import ArenaConfig, Obstacle
from .checks import ConfigError
from .controller import ControllerConfig
from .coordination import COORDINATION_MODES, DistributedConfig, FaultConfig
from .episode import (
    ACTION_MODES,
    AGENT_SETS,
    DECISION_MODES,
    INFOS,
    INVALID_ACTIONS,
    OBSERVATIONS,
    EnvConfig,
    make_config,
)
from .motion import (
    MOTION_MODELS,
    KinematicConfig,
    MotionModel,
    motion_names,
    register_motion_model,
    unregister_motion_model,
)
from .observation import FeatureConfig, ObservationBounds
from .radio import RadioConfig
from .rewards import RewardConfig
from .robot import RobotConfig, SensorConfig
from .tasks import (
    ARRIVAL_MODES,
    DEADLINE_REFERENCES,
    EXPIRED_RULES,
    OBJECTIVES,
    ArrivalConfig,
    DeadlineConfig,
    DiscoveryConfig,
    InspectionConfig,
    TaskSpec,
)
from .team import DEFAULT_SENSOR, SENSOR_TYPES, TeamConfig

__all__ = [
    "ACTION_MODES", "AGENT_SETS", "ARRIVAL_MODES", "COORDINATION_MODES", "DEADLINE_REFERENCES",
    "DECISION_MODES", "EXPIRED_RULES", "OBJECTIVES", "DeadlineConfig", "DiscoveryConfig",
    "INFOS", "INVALID_ACTIONS", "MOTION_MODELS", "OBSERVATIONS", "ArenaConfig",
    "ArrivalConfig", "ConfigError", "ControllerConfig", "DistributedConfig", "EnvConfig",
    "FaultConfig", "FeatureConfig", "InspectionConfig", "KinematicConfig", "MotionModel",
    "ObservationBounds", "Obstacle", "RadioConfig", "RewardConfig", "RobotConfig",
    "DEFAULT_SENSOR", "SENSOR_TYPES", "SensorConfig", "TaskSpec", "TeamConfig", "make_config",
    "motion_names", "register_motion_model",
    "unregister_motion_model",
]
