"""The coordination sections: the distributed mode's timing, and robot failures."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .checks import check, finite, non_negative
from .limits import MIN_PERIOD, at_least

COORDINATION_MODES = ("ideal", "distributed")
FAILED_ROBOTS = ("stay", "remove")


@dataclass(frozen=True)
class DistributedConfig:
    """Timing of ``coordination="distributed"`` (see :mod:`mrta_env.sim.coordination`).

    ``init_time`` (s): the initialisation phase (HELLO, the master's task list) before any
    robot may claim. ``bid_window`` (s): how long a bidder waits for its teammates' bids in
    a bidding round before it acts on those it has (it acts sooner when it has heard from
    every teammate it believes in play). ``announce_period`` (s): how often the announcer
    re-broadcasts the open tasks. ``heartbeat_timeout`` (s): a teammate not heard from (pose
    broadcasts are the heartbeat) for this long is believed failed, and the task it held is
    released in the believer's view.

    Lower bounds (see :mod:`mrta_env.config.limits`): every period here is at least 1 ms on
    its own; in a whole config ``bid_window`` and ``announce_period`` are at least
    ``control_period`` (messages are delivered on control ticks), and in the distributed
    mode ``heartbeat_timeout`` exceeds ``radio.pose_period + radio.latency`` (else every live
    teammate is believed failed between two of its broadcasts).
    """

    init_time: float = 1.0
    bid_window: float = 0.5
    announce_period: float = 5.0
    heartbeat_timeout: float = 5.0

    def __post_init__(self) -> None:
        non_negative("distributed.init_time", self.init_time)
        for name in ("bid_window", "announce_period", "heartbeat_timeout"):
            at_least(f"distributed.{name}", getattr(self, name), MIN_PERIOD)


@dataclass(frozen=True)
class FaultConfig:
    """Robot failures. ``schedule``: ``(time_s, robot_index)`` pairs, each robot failing at
    that time; ``rate``: random failures per robot per hour (exponential lifetimes, seeded by
    the episode seed; 0: none); ``battery_stop``: a robot whose battery
    (``robot.battery_capacity``) runs empty stops as a failure. A failed robot stops moving
    and sends nothing; ``failed_robots``: ``"stay"`` (it stands where it stopped, an obstacle)
    or ``"remove"`` (lifted off the floor)."""

    schedule: tuple[tuple[float, int], ...] = ()
    rate: float = 0.0
    battery_stop: bool = False
    failed_robots: str = "stay"

    def __post_init__(self) -> None:
        for entry in self.schedule:
            check(isinstance(entry, (tuple, list)) and len(entry) == 2,
                  f"faults.schedule entries are (time_s, robot_index) pairs, got {entry!r}")
            t, robot = entry
            finite("faults.schedule time", t)
            check(t >= 0, f"faults.schedule time must be >= 0 s, got {t!r}")
            check(isinstance(robot, int) and not isinstance(robot, bool) and robot >= 0,
                  f"faults.schedule robot index must be an integer >= 0, got {robot!r}")
        non_negative("faults.rate", self.rate)
        check(math.isfinite(self.rate), f"faults.rate must be finite, got {self.rate!r}")
        check(isinstance(self.battery_stop, bool),
              f"faults.battery_stop must be True or False, got {self.battery_stop!r}")
        check(self.failed_robots in FAILED_ROBOTS,
              f"faults.failed_robots must be one of {FAILED_ROBOTS}, got {self.failed_robots!r}")

    @property
    def any(self) -> bool:
        """Whether any failure can happen."""
        return bool(self.schedule) or self.rate > 0 or self.battery_stop
