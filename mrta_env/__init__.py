"""mrta_env: a PettingZoo arena of Coroware Corobots for multi-robot task allocation.

>>> import mrta_env
>>> env = mrta_env.parallel_env(num_robots=5, task_file="tasks.csv")  # doctest: +SKIP
"""

from __future__ import annotations

from typing import Any

from .config import (
    ArenaConfig,
    ArrivalConfig,
    ConfigError,
    ControllerConfig,
    EnvConfig,
    InspectionConfig,
    Obstacle,
    RadioConfig,
    RewardConfig,
    RobotConfig,
    SensorConfig,
    TaskSpec,
    make_config,
)
from .env import BoardView, MRTAParallelEnv
from .taskfile import TaskFileError, read_task_file, write_task_file
from .world import Event, Status, World

__version__ = "0.1.0"


def parallel_env(render_mode: str | None = None, **config: Any) -> MRTAParallelEnv:
    """The ParallelEnv; ``config`` takes any :class:`EnvConfig` key (see its docstring)."""
    return MRTAParallelEnv(render_mode=render_mode, **config)


def env(render_mode: str | None = None, **config: Any):  # noqa: ANN201 - PettingZoo AEC type
    """The AEC form of :func:`parallel_env` (through PettingZoo's ``parallel_to_aec``)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(render_mode=render_mode, **config))


__all__ = [
    "ArenaConfig", "ArrivalConfig", "BoardView", "ConfigError", "ControllerConfig",
    "EnvConfig", "Event", "InspectionConfig", "MRTAParallelEnv", "Obstacle", "RadioConfig",
    "RewardConfig", "RobotConfig", "SensorConfig", "Status", "TaskFileError", "TaskSpec",
    "World", "env", "make_config", "parallel_env", "read_task_file", "write_task_file",
]
