"""What keeps an episode honest and moving: the errors of the world's own invariants and the
bounds on the work of one step.

- :class:`InvariantError`: the simulation was about to break one of its own physical rules
  (two inspections of one task at once, an inspection by a robot that does not hold the
  task). It is a bug of a motion model, a coordination component or the world, never the
  user's mistake: the world raises it where the rule is applied (inspections begin in
  :meth:`mrta_env.sim.core.World._begin_inspection`), instead of quietly mending it.
- :class:`ProgressError`: simulated time stopped while the episode is not over.
  :class:`StalledClockError` (the world: more than :data:`MAX_EVENTS_AT_ONE_INSTANT` events
  in a row at one instant inside one step, the message naming every clock that is due) and
  :class:`LivelockError` (the env: more than ``MAX_STILL_STEPS`` steps in a row without the
  clock moving, the message naming the messages and timers that kept them coming);
  :func:`policies.rollout` adds the allocator's name and its protocol state.
- :data:`STEP_WORK_LIMIT`: a step runs at most this many events (event-driven models) or
  control ticks (ticking ones) and then returns, even when no decision is due, so that no
  call to ``step`` runs unbounded (a ``max_time`` of 1e12 s with nothing left to happen);
  the next step carries on from there.
"""

from __future__ import annotations

__all__ = ["MAX_EVENTS_AT_ONE_INSTANT", "STEP_WORK_LIMIT", "InvariantError", "LivelockError",
           "ProgressError", "StalledClockError"]

MAX_EVENTS_AT_ONE_INSTANT = 10_000  # events in a row at one instant, in one step
STEP_WORK_LIMIT = 100_000  # events or control ticks in one step


class InvariantError(RuntimeError):
    """The simulation was about to break one of its own rules; the message names the rule,
    the robot, the task and the time (s)."""


class ProgressError(RuntimeError):
    """Simulated time stopped advancing while the episode is not over."""


class StalledClockError(ProgressError):
    """A motion model processed :data:`MAX_EVENTS_AT_ONE_INSTANT` events in a row at one
    instant; the message names what was due then."""


class LivelockError(ProgressError):
    """Steps kept returning without the clock moving (the allocators' messages or timers
    answering each other); the message names the messages and timers."""
