"""Limits of a config: the shortest periods the simulation can honour, and the memory that a
team's per-robot-pair tables take. Both are refused at construction with a
:class:`~mrta_env.config.ConfigError` that names the key (and, for memory, the size), where
without them an episode would never finish a step or die with a raw ``MemoryError``.

Periods (s). Each section refuses its own periods below :data:`MIN_PERIOD` (1 ms) on its
own; the whole config (:class:`~mrta_env.config.EnvConfig`) then ties them to its clocks,
because the world acts on control ticks (sensing, radio delivery, the controller, task
events) and a control tick is a whole number of physics steps. The kinematic model has no
ticks, but the bounds are the same under it, so that one config means the same under either
model (the grid's motion axis runs one config in both):

- ``physics_dt`` >= 1 ms (:data:`MIN_PERIOD`): pymunk at 1 kHz; an 1800 s episode is then
  1.8 million physics steps.
- ``control_period`` >= ``physics_dt``: a control tick is at least one physics step (below
  half a step it rounded to zero steps, and the clock stood still).
- ``fixed_period``, ``redecide_after`` and ``controller.predict_period`` >= ``control_period``:
  decisions and collision prediction happen on control ticks, no sooner than the next one.
- ``max_time`` >= ``control_period``: an episode shorter than one tick does nothing.
- ``radio.pose_period`` >= ``control_period``: a robot reads its pose once per control tick,
  so a faster broadcast repeats the same reading (the physics model sends at most one per tick
  and fell ever further behind its schedule; the kinematic one sent every copy, without end
  at 1e-9 s).
- ``distributed.announce_period`` and ``distributed.bid_window`` >= ``control_period``:
  announcements go out on ticks (at 1e-9 s a tick never ended), and a bid is delivered on a
  tick at the earliest, so a shorter window closes before any reply can arrive.
- ``distributed.heartbeat_timeout`` > ``radio.pose_period + radio.latency`` (distributed mode
  only): a live teammate is heard once per pose period, each broadcast ``latency`` s late, so
  a shorter timeout believes every live teammate failed between two broadcasts.

Memory. A world holds tables with one entry per pair of robots: the radio's last pose and
time heard of every teammate (``(m, m, 6)`` and ``(m, m)`` float64, in every mode), the copy
of the poses a decision reads (``(m, m, 3)``), and in the distributed mode each robot's
belief of who inspected what (``(m, n, m)`` bool, ``n`` task slots) with its ``(m, m)`` and
``(m, n)`` tables. :func:`state_bytes` adds them up from the config;
:func:`check_state_size` refuses a config whose tables exceed :data:`MAX_STATE_BYTES`
(4 GiB: about 7,300 robots in the ideal mode). The arrays of one step's work and the API
layer's observations come on top (the full observation grows as robots x (robots + tasks)),
so the estimate is a lower bound of what an episode needs.
"""

from __future__ import annotations

from typing import Any

from .checks import ConfigError, finite

__all__ = ["MAX_STATE_BYTES", "MIN_PERIOD", "at_least", "check_state_size", "state_bytes"]

MIN_PERIOD = 1e-3  # s: the shortest period any section accepts on its own
MAX_STATE_BYTES = 4 * 2**30  # bytes of per-robot-pair tables a config may ask for
# bytes per entry of the tables (see the module docstring)
_POSE_TABLES = 6 * 8 + 8 + 3 * 8  # known_pose (m, m, 6), known_time (m, m), the view's copy
_BELIEF_PAIRS = 8 + 8  # heard (m, m) float64, mate_task (m, m) int64
_BELIEF_TASKS = 1 + 8 + 8  # known (m, n) bool, left and holder (m, n) int64


def at_least(name: str, value: float, bound: float, what: str = "") -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite number >= ``bound``; the
    message names ``name`` and the bound (``what`` says where the bound comes from)."""
    finite(name, value)
    if not value >= bound - 1e-12:
        where = f" ({what})" if what else ""
        raise ConfigError(f"{name} must be at least {bound:g} s{where}, got {value!r}")


def state_bytes(num_robots: int, capacity: int, distributed: bool) -> dict[str, int]:
    """Bytes of the per-robot-pair tables of ``num_robots`` robots and ``capacity`` task
    slots, by table group: ``radio`` (every mode) and, when ``distributed``, ``beliefs``."""
    m, n = int(num_robots), int(capacity)
    sizes = {"radio": _POSE_TABLES * m * m}
    if distributed:
        sizes["beliefs"] = m * n * m + _BELIEF_PAIRS * m * m + _BELIEF_TASKS * m * n
    return sizes


def _gib(nbytes: float) -> str:
    return f"{nbytes / 2**30:,.1f} GiB"


def check_state_size(cfg: Any, capacity: int, limit: int = MAX_STATE_BYTES) -> None:
    """Refuse (:class:`ConfigError`, saying the size) a config (an
    :class:`~mrta_env.config.EnvConfig`, duck-typed) whose per-robot-pair tables for
    ``capacity`` task slots would take more than ``limit`` bytes."""
    sizes = state_bytes(cfg.num_robots, capacity, cfg.coordination == "distributed")
    total = sum(sizes.values())
    if total <= limit:
        return
    parts = ", ".join(f"{k} {_gib(v)}" for k, v in sizes.items())
    raise ConfigError(
        f"num_robots={cfg.num_robots} with {capacity} task slot(s) needs about {_gib(total)} "
        f"for the tables of robot pairs ({parts}; the radio's pose tables grow as "
        "num_robots^2, the distributed beliefs as num_robots^2 x tasks), more than the limit "
        f"of {_gib(limit)} (mrta_env.config.limits.MAX_STATE_BYTES): use fewer robots")
