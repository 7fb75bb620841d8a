"""mrta_env: a PettingZoo arena of Coroware Corobots for multi-robot task allocation.

>>> import mrta_env
>>> env = mrta_env.parallel_env()   # 5 robots on the shipped world t12_w00
>>> env = mrta_env.parallel_env(num_robots=10, task_file=mrta_env.worlds.path("t24_w03"))

PettingZoo's conventions: :func:`parallel_env`, :func:`env` (AEC) and :func:`raw_env` (AEC,
unwrapped), also under the versioned name ``from mrta_env import mrta_v0``
(:mod:`mrta_env.mrta_v0`).

The package is the lowest layer of mrta: it never imports :mod:`policies`,
:mod:`baselines` or :mod:`train`. Inside it, the layers are

- :mod:`mrta_env.config`: frozen, validated configuration dataclasses (imports nothing else);
- :mod:`mrta_env.sim`: the simulation (world, arena, robots, controller, tasks, radio), no
  gymnasium/PettingZoo/pygame;
- :mod:`mrta_env.api`: the PettingZoo ParallelEnv, observations, features, rewards, metrics;
- :mod:`mrta_env.render`: pygame frames and videos (loaded only when rendering);
- :mod:`mrta_env.worlds`: the thesis's 40 shipped task files and their accessor.

Importing the package registers the single-robot Gymnasium view as ``mrta/SingleRobot-v0``
(:mod:`mrta_env.api.single`; ``gymnasium.make("mrta/SingleRobot-v0")``), and does nothing
else.
"""

from __future__ import annotations

from . import mrta_v0, worlds
from .api.env import DEFAULT_WORLD, MRTAParallelEnv, ResetOptionWarning
from .api.single import register as _register_gymnasium
from .config import (
    MOTION_MODELS,
    ArenaConfig,
    ArrivalConfig,
    ConfigError,
    ControllerConfig,
    EnvConfig,
    FeatureConfig,
    InspectionConfig,
    ObservationBounds,
    Obstacle,
    RadioConfig,
    RewardConfig,
    RobotConfig,
    SensorConfig,
    TaskSpec,
    make_config,
)
from .mrta_v0 import env, parallel_env, raw_env
from .sim.core import World
from .sim.messages import Field, Message, MessageKind
from .sim.motion import make_world
from .sim.records import Event, Status
from .sim.taskfile import TaskFileError, read_task_file, write_task_file
from .sim.views import BoardView

__version__ = "0.1.0"

_register_gymnasium()


__all__ = [
    "DEFAULT_WORLD", "MOTION_MODELS", "ArenaConfig", "ArrivalConfig", "BoardView",
    "ConfigError", "ControllerConfig", "EnvConfig", "Event", "FeatureConfig", "Field",
    "InspectionConfig", "MRTAParallelEnv", "Message", "MessageKind", "ObservationBounds",
    "Obstacle", "RadioConfig", "ResetOptionWarning", "RewardConfig", "RobotConfig",
    "SensorConfig", "Status", "TaskFileError", "TaskSpec", "World", "env", "make_config",
    "make_world", "mrta_v0", "parallel_env", "raw_env", "read_task_file", "worlds",
    "write_task_file",
]
