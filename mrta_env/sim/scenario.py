"""Turn a config into a checked scenario: the task list, the start poses, the task capacity.

Every impossible world is refused here, at construction, with a message that names the task:
a task outside the floor or inside an obstacle, a task needing more inspections than there
are robots (each inspection needs a distinct robot), an empty task list.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from ..config import ConfigError, EnvConfig, TaskSpec
from .deployment import Pose, default_poses, validate_poses
from .taskfile import read_task_file


@dataclass(frozen=True)
class Scenario:
    """What a world is built from: the task list (None for Poisson arrivals, which draw their
    own), the start poses (x, y, heading in m and rad) and the number of task slots."""

    tasks: tuple[TaskSpec, ...] | None
    start_poses: tuple[Pose, ...]
    capacity: int


def _obstacle_contains(cfg: EnvConfig, x: float, y: float) -> bool:
    for ob in cfg.arena.obstacles:
        c, s = math.cos(-ob.angle), math.sin(-ob.angle)
        lx = c * (x - ob.x) - s * (y - ob.y)
        ly = s * (x - ob.x) + c * (y - ob.y)
        if abs(lx) <= ob.width / 2 and abs(ly) <= ob.height / 2:
            return True
    return False


def check_tasks(tasks: tuple[TaskSpec, ...], cfg: EnvConfig, source: str) -> None:
    """Raise ConfigError naming the first task that makes the world impossible."""
    if not tasks:
        raise ConfigError(f"{source}: the task list is empty")
    hw, hh = cfg.arena.width / 2, cfg.arena.height / 2
    for i, t in enumerate(tasks):
        if not (abs(t.x) < hw and abs(t.y) < hh):
            raise ConfigError(f"{source}: task {i} at ({t.x}, {t.y}) lies outside the "
                              f"{cfg.arena.width} x {cfg.arena.height} m arena")
        if _obstacle_contains(cfg, t.x, t.y):
            raise ConfigError(f"{source}: task {i} at ({t.x}, {t.y}) lies inside an obstacle")
        if t.inspections > cfg.num_robots:
            raise ConfigError(
                f"{source}: task {i} needs {t.inspections} inspections but there are only "
                f"{cfg.num_robots} robots (each inspection needs a distinct robot)")
    if cfg.arrivals.mode == "static" and any(t.arrival_time > 0 for t in tasks):
        warnings.warn(f"{source}: arrivals mode 'static' puts every task at t = 0 and ignores "
                      "the arrival_time column; use arrivals='scheduled' to honour it",
                      stacklevel=3)


def build_scenario(cfg: EnvConfig) -> Scenario:
    """Load and check the tasks and start poses of a config."""
    tasks: tuple[TaskSpec, ...] | None
    if cfg.task_file is not None:
        source = str(cfg.task_file)
        tasks = tuple(read_task_file(cfg.task_file))
    elif cfg.tasks is not None:
        source = "tasks"
        tasks = tuple(cfg.tasks)
    else:
        source, tasks = "poisson arrivals", None
    if tasks is not None:
        check_tasks(tasks, cfg, source)
        capacity = len(tasks)
    else:
        lo, hi = cfg.arrivals.inspections_range
        if hi > cfg.num_robots:
            raise ConfigError(f"arrivals.inspections_range goes up to {hi} inspections but "
                              f"there are only {cfg.num_robots} robots")
        if cfg.arrivals.wall_margin >= min(cfg.arena.width, cfg.arena.height) / 2:
            raise ConfigError("arrivals.wall_margin leaves no room for tasks in the arena")
        capacity = cfg.arrivals.max_tasks
    if cfg.start_poses is not None:
        poses = tuple(tuple(float(v) for v in p) for p in cfg.start_poses)
    else:
        poses = tuple(default_poses(cfg.num_robots, cfg.arena, cfg.robot))
    validate_poses(list(poses), cfg.arena, cfg.robot)
    return Scenario(tasks=tasks, start_poses=poses, capacity=capacity)
