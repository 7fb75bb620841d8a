"""When robots fail: the scheduled failures, seeded random lifetimes and empty batteries of
:class:`~mrta_env.config.FaultConfig`."""

from __future__ import annotations

import numpy as np

from ..config import FaultConfig

__all__ = ["FaultClock"]

SECONDS_PER_HOUR = 3600.0
JOULES_PER_WH = 3600.0


class FaultClock:
    """The failure time of each of ``m`` robots (s; inf: none), drawn at :meth:`reset`;
    ``fail_at`` changes only through :meth:`reset` and :meth:`clear`, which keep the
    earliest of them (:attr:`next_time`, asked at every event). The world clears a robot
    when it leaves play, failed or retired: a failure scheduled for a robot already out of
    play means nothing (and a time left pending would be due for ever, stopping an
    event-driven clock)."""

    def __init__(self, cfg: FaultConfig, m: int, battery_wh: float) -> None:
        self.cfg = cfg
        self.m = m
        self.capacity_j = battery_wh * JOULES_PER_WH
        self.fail_at = np.full(m, np.inf)
        self.reason = ["" for _ in range(m)]
        self._next = float("inf")

    def _earliest(self) -> float:
        return float(self.fail_at[self.fail_at.argmin()]) if self.m else float("inf")

    def reset(self, rng: np.random.Generator) -> None:
        """Scheduled times and, with a failure rate, one exponential lifetime per robot."""
        self.fail_at = np.full(self.m, np.inf)
        self.reason = ["" for _ in range(self.m)]
        if self.cfg.rate > 0:
            lifetimes = rng.exponential(SECONDS_PER_HOUR / self.cfg.rate, size=self.m)
            self.fail_at = lifetimes
            self.reason = ["random"] * self.m
        for t, robot in self.cfg.schedule:
            if t < self.fail_at[robot]:
                self.fail_at[robot] = float(t)
                self.reason[robot] = "scheduled"
        self._next = self._earliest()

    def due(self, time: float, alive: np.ndarray, energy: np.ndarray) -> list[tuple[int, str]]:
        """``(robot, reason)`` of the robots in play whose failure has come at ``time`` (s):
        their time is due, or (with ``battery_stop``) their ``energy`` (J) used up the
        battery."""
        if not self.may_be_due(time):
            return []
        out = [(int(r), self.reason[r]) for r in np.flatnonzero(alive & (self.fail_at
                                                                          <= time + 1e-9))]
        if self.cfg.battery_stop:
            empty = alive & (energy >= self.capacity_j) & ~(self.fail_at <= time + 1e-9)
            out += [(int(r), "battery") for r in np.flatnonzero(empty)]
        return out

    def may_be_due(self, time: float) -> bool:
        """Whether some failure may come at ``time`` (s): False is certain (no scheduled or
        random failure time has come, and no battery runs out), the common case, decided
        without the per-robot arrays."""
        return self.cfg.battery_stop or self.next_time <= time + 1e-9

    def clear(self, robot: int) -> None:
        """``robot`` left play (it failed, was failed by hand, or retired): no failure of it
        is pending."""
        self.fail_at[robot] = np.inf
        self._next = self._earliest()

    @property
    def next_time(self) -> float:
        """The earliest scheduled or random failure time (s) still ahead."""
        return self._next
