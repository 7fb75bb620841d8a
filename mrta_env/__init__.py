"""mrta_env: a PettingZoo arena of Coroware Corobots for multi-robot task allocation.

>>> import mrta_env
>>> env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t12_w00"))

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

from typing import Any

from . import worlds
from .api.env import MRTAParallelEnv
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
from .sim.core import World
from .sim.messages import Field, Message, MessageKind
from .sim.motion import make_world
from .sim.records import Event, Status
from .sim.taskfile import TaskFileError, read_task_file, write_task_file
from .sim.views import BoardView

__version__ = "0.1.0"

_register_gymnasium()


def parallel_env(render_mode: str | None = None, **config: Any) -> MRTAParallelEnv:
    """The ParallelEnv; ``config`` takes any :class:`EnvConfig` key (see its docstring)."""
    return MRTAParallelEnv(render_mode=render_mode, **config)


def env(render_mode: str | None = None, **config: Any):  # noqa: ANN201 - PettingZoo AEC type
    """The AEC form of :func:`parallel_env` (through PettingZoo's ``parallel_to_aec``)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(render_mode=render_mode, **config))


__all__ = [
    "MOTION_MODELS", "ArenaConfig", "ArrivalConfig", "BoardView", "ConfigError",
    "ControllerConfig", "EnvConfig", "Event", "FeatureConfig", "Field", "InspectionConfig",
    "MRTAParallelEnv", "Message", "MessageKind", "ObservationBounds", "Obstacle",
    "RadioConfig", "RewardConfig", "RobotConfig", "SensorConfig", "Status", "TaskFileError",
    "TaskSpec", "World", "env", "make_config", "make_world", "parallel_env",
    "read_task_file", "worlds", "write_task_file",
]
