"""The task sections: one task of a task list, how tasks arrive, and what an inspection is."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from .checks import check, finite, non_negative, positive
from .team import check_sensor_name, sensor_type_table


@dataclass(frozen=True)
class InspectionConfig:
    """An inspection happens when the assigned robot's centre comes within ``radius`` (m) of the
    task's centroid (the thesis: "arrive at the centroid"; 0.5 m is about a robot length) and
    stays there for ``dwell_time`` (s). Afterwards a robot that gets no new task backs off to
    ``clearance`` (m) from the centroid so that the next inspector can reach it (0: stay).

    Physics model only (the kinematic model has no jams): with ``retired_robots="stay"`` a
    robot that retires within ``park_clearance`` (m) of a task still to be done first parks
    at the nearest spot at least that far from every such task (its clock has stopped; 0:
    retire where it stands). ``give_up_after`` (s; 0: off, the default) is a progress
    watchdog: a holder whose distance to its task has not shrunk by 0.1 m for that long
    gives the task up (a ``give_up`` event, counted in ``metrics()["tasks_given_up"]``),
    drives ``controller.yield_distance`` away from it and is free to re-decide."""

    radius: float = 0.5
    dwell_time: float = 0.0
    clearance: float = 1.0
    park_clearance: float = 1.5
    give_up_after: float = 0.0

    def __post_init__(self) -> None:
        positive("inspection.radius", self.radius)
        non_negative("inspection.dwell_time", self.dwell_time)
        non_negative("inspection.clearance", self.clearance)
        non_negative("inspection.park_clearance", self.park_clearance)
        non_negative("inspection.give_up_after", self.give_up_after)


ARRIVAL_MODES = ("static", "scheduled", "poisson")

# what the episode's rewards and its headline metric measure (EnvConfig.objective)
OBJECTIVES = ("makespan", "weighted_completion", "missed_weighted")
DEADLINE_REFERENCES = ("absolute", "arrival", "discovery")
EXPIRED_RULES = ("remove", "penalty")


@dataclass(frozen=True)
class DeadlineConfig:
    """What a task's ``deadline`` means (:class:`TaskSpec`).

    ``reference``: ``"absolute"`` (default: the deadline is a time, s, not before the task's
    arrival), ``"arrival"`` (seconds after the task arrives) or ``"discovery"`` (seconds
    after a robot discovers it; needs ``discovery.enabled``, see :class:`DiscoveryConfig`).
    ``expired``:
    ``"remove"`` (default: at its deadline a task leaves the board unfinished, an
    ``expiry`` event; robots driving to or inspecting it are freed, an ``abandon`` event
    each, and no inspection of it begins from that instant on) or ``"penalty"`` (it stays
    and may still be completed; its lateness counts in the metrics). A task expires at the
    first instant ``t >= deadline`` the world looks (the kinematic model at that exact
    time, the physics model at the first control tick at or after it), before the
    inspections of that instant: a robot that reaches the task at its deadline is too
    late."""

    reference: str = "absolute"
    expired: str = "remove"

    def __post_init__(self) -> None:
        check(self.reference in DEADLINE_REFERENCES,
              f"deadlines.reference must be one of {DEADLINE_REFERENCES}, got "
              f"{self.reference!r}")
        check(self.expired in EXPIRED_RULES,
              f"deadlines.expired must be one of {EXPIRED_RULES}, got {self.expired!r}")


@dataclass(frozen=True)
class DiscoveryConfig:
    """Tasks found by exploring (off by default: the thesis's tasks are known when they
    arrive). With ``enabled`` a task that has arrived stays hidden until some robot in play
    comes within ``radius`` (m, the detection range of its sensor; 2 m by default, an
    assumption about a camera spotting an object of interest) of its centroid; only then does
    it appear on the board (a ``discovery`` event, then its ``arrival``). Free robots explore
    a shared coverage grid of square cells of side at most ``cell`` (m; None: the radius),
    going to the nearest unvisited cell centroid; a cell is visited when a robot comes
    within ``radius - half diagonal`` of its centroid, so that everything in it was within
    range (``cell`` must be below ``radius * sqrt(2)``, checked with the whole config).
    ``coverage_period`` (s): the interval of the coverage series in the metrics. See
    :mod:`mrta_env.sim.discovery`.

    ``ranges``: a detection range (m) per sensor type, e.g. ``{"camera": 2.0, "thermal":
    3.5}`` (None: every type sees ``radius``; a type it does not name sees ``radius``). A
    robot detects with the longest range of the sensor types it carries (``team.sensors``;
    a Corobot carries the camera). Cells are then of side at most the team's shortest
    detection radius (unless ``cell`` is given, below that radius * sqrt(2)), and a cell is
    visited when a robot comes within its own radius - half diagonal of the centroid."""

    enabled: bool = False
    radius: float = 2.0
    cell: float | None = None
    coverage_period: float = 10.0
    ranges: Mapping[str, float] | tuple[tuple[str, float], ...] | None = None

    def __post_init__(self) -> None:
        check(isinstance(self.enabled, bool),
              f"discovery.enabled must be True or False, got {self.enabled!r}")
        finite("discovery.radius", self.radius)
        positive("discovery.radius", self.radius)
        if self.cell is not None:
            finite("discovery.cell", self.cell)
            positive("discovery.cell", self.cell)
        finite("discovery.coverage_period", self.coverage_period)
        positive("discovery.coverage_period", self.coverage_period)
        if self.ranges is not None:
            object.__setattr__(self, "ranges", sensor_type_table(
                "discovery.ranges", self.ranges, "ranges in m", lambda r: r > 0,
                "a finite range > 0 m"))

    def robot_radii(self, kits: tuple[tuple[str, ...], ...]) -> tuple[float, ...]:
        """Each robot's detection radius (m) for its sensor types ``kits``: the longest
        range among them (``ranges``, else ``radius``)."""
        table = dict(self.ranges or ())
        return tuple(max(table.get(t, self.radius) for t in kit) for kit in kits)

    def cell_side(self, radii: tuple[float, ...] | None = None) -> float:
        """The largest cell side (m) of the coverage grid for a team of detection ``radii``
        (m; None: every robot sees ``radius``): ``cell``, else the shortest radius."""
        if self.cell is not None:
            return self.cell
        return self.radius if not radii else min(radii)


@dataclass(frozen=True)
class ArrivalConfig:
    """How tasks arrive.

    ``static``: every task of the task list at t = 0 (the thesis's setup). ``scheduled``: each
    task at its ``arrival_time``. ``poisson``: ``max_tasks`` tasks arrive as a Poisson process of
    ``rate`` tasks per second, placed by the thesis's rules: at least ``wall_margin`` (m) from
    the walls, at least ``min_separation`` (m) from every other task, ``inspections`` drawn
    uniformly from ``inspections_range`` (inclusive), coordinates rounded to the hundredths,
    and only where a robot can reach (see :mod:`mrta_env.sim.reach`). ``initial`` tasks are
    placed at t = 0 before the process starts; more than fit the arena at once is an error.
    When the board is full (no room ``min_separation`` from the tasks on it), an arrival
    waits until a task completes and frees room, and is counted in the metrics'
    ``arrivals_deferred``.
    """

    mode: str = "static"
    rate: float = 0.05
    max_tasks: int = 24
    initial: int = 0
    inspections_range: tuple[int, int] = (3, 5)
    wall_margin: float = 1.0
    min_separation: float = 2.0

    def __post_init__(self) -> None:
        check(self.mode in ARRIVAL_MODES, f"arrivals.mode must be one of {ARRIVAL_MODES}, got "
               f"{self.mode!r}")
        positive("arrivals.rate", self.rate)
        check(isinstance(self.max_tasks, int) and self.max_tasks >= 1,
               f"arrivals.max_tasks must be an integer >= 1, got {self.max_tasks!r}")
        check(isinstance(self.initial, int) and 0 <= self.initial <= self.max_tasks,
               f"arrivals.initial must be an integer in [0, max_tasks], got {self.initial!r}")
        check(isinstance(self.inspections_range, tuple) and len(self.inspections_range) == 2,
              f"arrivals.inspections_range must be a pair (lo, hi), got "
              f"{self.inspections_range!r}")
        lo, hi = self.inspections_range
        check(isinstance(lo, int) and isinstance(hi, int) and 1 <= lo <= hi,
               f"arrivals.inspections_range must be integers 1 <= lo <= hi, got "
               f"{self.inspections_range!r}")
        non_negative("arrivals.wall_margin", self.wall_margin)
        non_negative("arrivals.min_separation", self.min_separation)


@dataclass(frozen=True)
class TaskSpec:
    """One task of a task list: centroid ``(x, y)`` (m), required ``inspections`` (distinct
    robots), ``arrival_time`` (s), optional ``deadline`` (s) and ``priority`` (a positive
    weight, 1 by default).

    ``deadline``: the task expires then (see :class:`DeadlineConfig`): an absolute time (s,
    the default ``deadlines.reference="absolute"``; it must not be before ``arrival_time``,
    checked where the world is built, which knows the reference) or
    seconds after the task's arrival (``reference="arrival"``). ``priority`` weights the
    task in the objectives ``"weighted_completion"`` and ``"missed_weighted"`` (see
    :data:`OBJECTIVES`).

    ``sensor``: the sensor type its inspections need (None: any; see
    :class:`~mrta_env.config.TeamConfig`), checked against the team's registry where the
    world is built. ``confidence``: the total inspection confidence that completes it
    (None: ``inspections``, each inspection by the Corobot's camera counting 1, the
    thesis's rule); a task is complete when the sum of its inspections' confidences
    reaches it (thesis 5.2: a weak inspection "may require supplemental inspections").
    ``sensor_confidence``: the part of that total that must come from inspections made
    with ``sensor`` (None: all of it, so every inspection needs the sensor); the rest may
    come from any sensor: the sensor type is then required for some of the task's
    inspections, not all (see :class:`~mrta_env.config.TeamConfig`)."""

    x: float
    y: float
    inspections: int
    arrival_time: float = 0.0
    deadline: float | None = None
    priority: float = 1.0
    sensor: str | None = None
    confidence: float | None = None
    sensor_confidence: float | None = None

    def __post_init__(self) -> None:
        finite("task.x", self.x)
        finite("task.y", self.y)
        check(isinstance(self.inspections, int) and not isinstance(self.inspections, bool)
               and self.inspections >= 1,
               f"task.inspections must be an integer >= 1, got {self.inspections!r}")
        non_negative("task.arrival_time", self.arrival_time)
        if self.deadline is not None:
            finite("task.deadline", self.deadline)
            non_negative("task.deadline", self.deadline)
        finite("task.priority", self.priority)
        positive("task.priority", self.priority)
        if self.sensor is not None:
            check_sensor_name("task.sensor", self.sensor)
        if self.confidence is not None:
            finite("task.confidence", self.confidence)
            positive("task.confidence", self.confidence)
        if self.sensor_confidence is not None:
            finite("task.sensor_confidence", self.sensor_confidence)
            positive("task.sensor_confidence", self.sensor_confidence)
            check(self.sensor is not None, "task.sensor_confidence needs task.sensor (the "
                  "sensor type that part of the confidence must come from)")
            check(self.sensor_confidence <= self.required_confidence + 1e-9,
                  f"task.sensor_confidence ({self.sensor_confidence:g}) exceeds the task's "
                  f"required confidence ({self.required_confidence:g}; task.confidence, else "
                  "task.inspections)")

    @property
    def required_confidence(self) -> float:
        """The total confidence that completes the task (``confidence``, else
        ``inspections``)."""
        return float(self.inspections if self.confidence is None else self.confidence)

    @property
    def sensor_part(self) -> float:
        """The confidence that must come from inspections with ``sensor``: all of it
        (``sensor_confidence`` None), the given part, or 0 without ``sensor``."""
        if self.sensor is None:
            return 0.0
        if self.sensor_confidence is None:
            return self.required_confidence
        return float(self.sensor_confidence)

    @property
    def sensor_for_some(self) -> bool:
        """The sensor type is required for only part of the confidence (some of the
        inspections): ``sensor_confidence`` below the required total."""
        return self.sensor is not None and self.sensor_part < self.required_confidence - 1e-9
