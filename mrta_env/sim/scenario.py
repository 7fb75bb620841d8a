"""Turn a config into a checked scenario: the task list, the start poses, the task capacity.

Every impossible world is refused here, at construction, with a message that names the task
(its file and line for a task file, its index for a task list): a task outside the floor, one
a robot cannot reach (closer than the robot's radius to a wall or an obstacle, or walled off
by obstacles: see :mod:`mrta_env.sim.reach`), a task needing more inspections than there are
robots (each inspection needs a distinct robot) or, with sensor types, a required
confidence that the distinct robots able to inspect it cannot reach, or an unknown sensor
type; an empty task list; start poses off the
floor, inside an obstacle or overlapping; Poisson arrivals with no reachable room, or more
initial tasks than fit at once (see :class:`PoissonPlan`); a team whose tables of robot pairs
would not fit in memory (:func:`mrta_env.config.limits.check_state_size`, checked before any
of them, or the start poses, is built).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..config import ConfigError, EnvConfig, TaskSpec
from ..config.limits import check_state_size
from .deployment import Pose, default_poses, validate_poses
from .placement import packing_bound
from .reach import Reachability
from .taskfile import read_task_rows


@dataclass(frozen=True)
class PoissonPlan:
    """Where Poisson arrivals may be placed: the thesis's rules of
    :class:`~mrta_env.config.ArrivalConfig` plus :attr:`reach`, so that every task drawn is
    one a robot can reach. ``fits_at_once`` (:func:`~mrta_env.sim.placement.packing_bound`)
    bounds how many tasks can be on the board together; arrivals beyond what fits wait for
    room (see :class:`~mrta_env.sim.arrivals.PoissonArrivals`)."""

    reach: Reachability
    fits_at_once: int


@dataclass(frozen=True)
class Scenario:
    """What a world is built from: the task list (for Poisson arrivals, the
    :class:`PoissonPlan` that places them), the start poses (x, y, heading in m and rad),
    the number of task slots, the scenario :attr:`features` it uses beyond the thesis's
    world (:data:`FEATURES`) and where robots can go (:attr:`reach`; None: not computed)."""

    tasks: tuple[TaskSpec, ...] | PoissonPlan
    start_poses: tuple[Pose, ...]
    capacity: int
    features: frozenset[str] = frozenset()
    reach: Reachability | None = None


# the scenario features beyond the thesis's world that an allocator must declare it handles
# (policies.spec.AllocatorSpec.handles): "priorities", a weighted objective (the tasks'
# priorities count); "deadlines", some task has a deadline; "speeds", robots of mixed top
# speeds (team.speeds); "sensors", robots of chosen sensor types (team.sensors) or tasks that
# require a sensor type or a total confidence (TaskSpec.sensor, TaskSpec.confidence);
# "discovery", tasks hidden until found by exploring (discovery.enabled)
FEATURES = ("priorities", "deadlines", "speeds", "sensors", "discovery")


def scenario_features(cfg: EnvConfig, tasks: tuple[TaskSpec, ...] | PoissonPlan
                      ) -> frozenset[str]:
    """The :data:`FEATURES` a world of ``cfg`` with ``tasks`` uses."""
    out = set()
    if cfg.objective != "makespan":
        out.add("priorities")
    if isinstance(tasks, tuple) and any(t.deadline is not None for t in tasks):
        out.add("deadlines")
    if cfg.team.speeds is not None:
        out.add("speeds")
    if uses_sensors(cfg, tasks):
        out.add("sensors")
    if cfg.discovery.enabled:
        out.add("discovery")
    return frozenset(out)


def uses_sensors(cfg: EnvConfig, tasks: tuple[TaskSpec, ...] | PoissonPlan) -> bool:
    """Whether the sensor rules are on: ``team.sensors`` is set, or some task requires a
    sensor type or a total confidence."""
    return cfg.team.sensors is not None or (isinstance(tasks, tuple) and any(
        t.sensor is not None or t.confidence is not None for t in tasks))


def confidence_matrix(cfg: EnvConfig) -> tuple[np.ndarray, tuple[str, ...]]:
    """(m, S) the confidence of one inspection by each robot with each known sensor type
    (0 where it lacks it), and the S type names (sorted)."""
    table = cfg.team.confidence_table()
    names = tuple(sorted(table))
    out = np.zeros((cfg.num_robots, len(names)))
    for i, kit in enumerate(cfg.team.robot_sensors(cfg.num_robots)):
        for name in kit:
            out[i, names.index(name)] = table[name]
    return out, names


def _check_sensor_task(t: TaskSpec, i: int, cfg: EnvConfig, where: str,
                       conf: tuple[np.ndarray, tuple[str, ...]]) -> None:
    """A task of a world with sensor rules: a known sensor type, and a total confidence
    that the team's distinct robots can reach (each inspects it at most once)."""
    if cfg.coordination != "ideal":
        raise ConfigError(f"{where}: task {i} requires a sensor type or a confidence "
                          "(task.sensor, task.confidence), which needs coordination='ideal' "
                          f"(got {cfg.coordination!r})")
    matrix, names = conf
    if t.sensor is not None and t.sensor not in names:
        raise ConfigError(f"{where}: task {i} requires an unknown sensor type "
                          f"(task.sensor = {t.sensor!r}); known: {', '.join(names)} "
                          "(team.sensor_types adds types)")
    col = matrix.max(axis=1) if t.sensor is None else matrix[:, names.index(t.sensor)]
    if t.sensor_for_some:  # the type's part from its carriers, the rest from anyone's best
        part = float(col.sum())
        if part < t.sensor_part - 1e-9:
            raise ConfigError(
                f"{where}: task {i} needs {t.sensor_part:g} of its confidence from "
                f"{t.sensor!r} (task.sensor_confidence) but the {int((col > 0).sum())} robots "
                f"carrying it add up to {part:g}; team.sensors)")
        col = np.where(col > 0, col, matrix.max(axis=1))
    reach = float(col.sum())
    if reach < t.required_confidence - 1e-9:
        field = "task.confidence" if t.confidence is not None else "task.inspections"
        raise ConfigError(
            f"{where}: task {i} has a required confidence that no team can reach ({field}: "
            f"{t.required_confidence:g}; the {int((col > 0).sum())} distinct robots able to "
            f"inspect it{'' if t.sensor is None else f' with {t.sensor!r}'} add up to "
            f"{reach:g}; team.sensors)")


def check_tasks(tasks: tuple[TaskSpec, ...], cfg: EnvConfig, source: str,
                reach: Reachability, lines: tuple[int, ...] | None = None) -> None:
    """Raise ConfigError naming the first task that makes the world impossible; ``lines``
    (the task file's line of each task) puts ``source:line`` in the message."""
    if not tasks:
        raise ConfigError(f"{source}: the task list is empty")
    hw, hh = cfg.arena.width / 2, cfg.arena.height / 2
    conf = confidence_matrix(cfg) if uses_sensors(cfg, tasks) else None
    for i, t in enumerate(tasks):
        where = f"{source}:{lines[i]}" if lines else source
        if not (abs(t.x) < hw and abs(t.y) < hh):
            raise ConfigError(f"{where}: task {i} at ({t.x}, {t.y}) lies outside the "
                              f"{cfg.arena.width} x {cfg.arena.height} m arena")
        why = reach.why_not(t.x, t.y)
        if why is not None:
            raise ConfigError(f"{where}: task {i} at ({t.x}, {t.y}) {why}; it could never be "
                              "inspected")
        if t.deadline is not None:
            _check_deadline(t, i, cfg, where)
        if conf is not None:
            _check_sensor_task(t, i, cfg, where, conf)
        elif t.inspections > cfg.num_robots:
            raise ConfigError(
                f"{where}: task {i} needs {t.inspections} inspections but there are only "
                f"{cfg.num_robots} robots (num_robots; each inspection needs a distinct robot)")
    if cfg.arrivals.mode == "static" and any(t.arrival_time > 0 for t in tasks):
        warnings.warn(f"{source}: arrivals mode 'static' puts every task at t = 0 and ignores "
                      "the arrival_time column; use arrivals='scheduled' to honour it",
                      stacklevel=3)


def _check_deadline(t: TaskSpec, i: int, cfg: EnvConfig, where: str) -> None:
    """A task's deadline: not before its arrival (an absolute deadline), and only where the
    coordination mode supports deadlines."""
    if cfg.coordination != "ideal":
        raise ConfigError(f"{where}: task {i} has a deadline (task.deadline), which needs "
                          f"coordination='ideal' (got {cfg.coordination!r})")
    if cfg.deadlines.reference == "absolute":
        arrival = t.arrival_time if cfg.arrivals.mode == "scheduled" else 0.0
        if t.deadline < arrival:
            raise ConfigError(f"{where}: task {i}'s deadline (task.deadline = {t.deadline} s) "
                              f"is before its arrival ({arrival} s); with "
                              "deadlines.reference='arrival' it counts from the arrival")


def poisson_plan(cfg: EnvConfig, reach: Reachability) -> PoissonPlan:
    """Check that Poisson arrivals can be placed and return where; ConfigError otherwise."""
    arr = cfg.arrivals
    lo, hi = arr.inspections_range
    if hi > cfg.num_robots:
        raise ConfigError(f"arrivals.inspections_range goes up to {hi} inspections but "
                          f"there are only {cfg.num_robots} robots (num_robots; each "
                          "inspection needs a distinct robot)")
    if cfg.team.sensors is not None:
        reach = float(confidence_matrix(cfg)[0].max(axis=1).sum())
        if hi > reach + 1e-9:
            raise ConfigError(f"arrivals.inspections_range goes up to {hi} inspections, a "
                              "required confidence that no team can reach: the team's best "
                              f"sensors add up to {reach:g} (team.sensors)")
    margin = max(arr.wall_margin, reach.radius)
    hw, hh = cfg.arena.width / 2, cfg.arena.height / 2
    if margin >= min(hw, hh):
        raise ConfigError(f"arrivals.wall_margin ({arr.wall_margin} m; robots need "
                          f"{reach.radius:.3g} m) leaves no room for tasks in the arena")
    room = _grid(hw - margin, hh - margin)
    if not reach.reachable(room).any():
        raise ConfigError("poisson arrivals: obstacles leave no room a robot can reach for "
                          f"tasks ({arr.wall_margin} m from the walls)")
    bound = packing_bound((hw, hh), margin, arr.min_separation)
    if arr.initial > bound:
        raise ConfigError(
            f"arrivals.initial ({arr.initial}) tasks cannot be on the board at once: at most "
            f"{bound} fit {arr.min_separation} m apart in the {cfg.arena.width} x "
            f"{cfg.arena.height} m arena (Oler's packing bound)")
    return PoissonPlan(reach=reach, fits_at_once=bound)


def _grid(hx: float, hy: float, n: int = 81) -> np.ndarray:
    xs, ys = np.linspace(-hx, hx, n), np.linspace(-hy, hy, n)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])


def build_scenario(cfg: EnvConfig) -> Scenario:
    """Load and check the tasks and start poses of a config (the team's memory first)."""
    rows = read_task_rows(cfg.task_file) if cfg.task_file is not None else None
    if rows is not None:
        capacity = len(rows)
    elif cfg.tasks is not None:
        capacity = len(cfg.tasks)
    else:
        capacity = cfg.arrivals.max_tasks
    check_state_size(cfg, capacity)
    if cfg.start_poses is not None:
        poses = tuple(tuple(float(v) for v in p) for p in cfg.start_poses)
    else:
        poses = tuple(default_poses(cfg.num_robots, cfg.arena, cfg.robot))
    validate_poses(list(poses), cfg.arena, cfg.robot, given=cfg.start_poses is not None)
    reach = Reachability(cfg.arena, cfg.robot.radius, [p[:2] for p in poses])
    tasks: tuple[TaskSpec, ...] | PoissonPlan
    if rows is not None:
        tasks = tuple(spec for _, spec in rows)
        check_tasks(tasks, cfg, str(cfg.task_file), reach, tuple(n for n, _ in rows))
    elif cfg.tasks is not None:
        tasks = tuple(cfg.tasks)
        check_tasks(tasks, cfg, "tasks", reach)
    else:
        tasks = poisson_plan(cfg, reach)
    return Scenario(tasks=tasks, start_poses=poses, capacity=capacity,
                    features=scenario_features(cfg, tasks), reach=reach)
