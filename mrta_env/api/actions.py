"""Checking the env's actions and turning them into claims or wheel commands.

An allocate-mode action is an integer in ``[0, n)``: ``0`` = no new assignment, any other
value claims the task it names in the observation mode (:mod:`mrta_env.api.modes`: a task id
+ 1 for the flat observations, a slot + 1 for the features). A claim is valid only when the
robot may claim that task now; a masked claim is dropped and counted (the default,
``invalid_action="ignore"``) or raises ``ValueError`` naming the agent, the action and why
(``invalid_action="raise"``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..sim.core import World
from ..sim.records import Status
from .modes import ObservationMode

__all__ = ["claims_of", "wheel_action", "wheel_commands"]


def _as_int(agent: str, action: Any, n: int) -> int:
    """The action as an int in ``[0, n)``; ``ValueError`` otherwise."""
    integral = isinstance(action, (int, np.integer)) or (
        isinstance(action, np.ndarray) and action.shape == ()
        and np.issubdtype(action.dtype, np.integer))
    if isinstance(action, (bool, np.bool_)) or not integral:
        raise ValueError(f"action for {agent} must be an integer in [0, {n - 1}], got "
                         f"{action!r}")
    a = int(action)
    if not 0 <= a < n:
        raise ValueError(f"action {a} for {agent} is outside Discrete({n})")
    return a


def claims_of(actions: Mapping[str, Any], index: Mapping[str, int], world: World,
              mode: ObservationMode, raise_masked: bool, invalid: dict[str, int]
              ) -> dict[int, int]:
    """``{robot: task}`` of the valid non-zero actions. A masked one raises ``ValueError``
    (``raise_masked``) or is counted in ``invalid[agent]`` and dropped."""
    claims: dict[int, int] = {}
    for agent, action in actions.items():
        a = _as_int(agent, action, mode.n_actions)
        if a == 0:
            continue
        i = index[agent]
        task = mode.task_of(i, a)
        if task < 0 or not world.may_claim(i, task):
            if raise_masked:
                raise ValueError(why_masked(world, mode, agent, i, a, task))
            invalid[agent] = invalid.get(agent, 0) + 1
            continue
        claims[i] = task
    return claims


def why_masked(world: World, mode: ObservationMode, agent: str, robot: int,
               action: int, task: int) -> str:
    """The message of a masked action ``action`` of ``agent`` (robot index ``robot``) that
    would claim ``task`` (-1: an empty or masked feature slot)."""
    b, i = world.board, robot
    what = (f"task slot {action - 1}" + (f", task {task}" if task >= 0 else "")
            if mode.slot_actions else f"claim task {task}")
    if world.status[i] != Status.FREE:
        held = f" (holds task {world.task[i]})" if world.task[i] >= 0 else ""
        why = f"the robot is {Status(world.status[i]).name.lower()}{held}"
    elif task < 0:
        why = "the slot holds no task this robot may claim"
    elif not b.arrived[task]:
        why = "the task has not arrived"
    elif b.complete[task]:
        why = "the task is complete"
    elif b.expired[task]:
        why = "the task expired (its deadline passed)"
    elif b.assigned[task] >= 0:
        why = f"robot {b.assigned[task]} holds the task"
    elif b.able is not None and not b.able[i, task]:
        why = f"the robot may not inspect it: {b.unable_why(i, task)}"
    else:
        why = "the robot already inspected the task"
    return f"masked action {action} ({what}) for {agent}: {why}"


def wheel_action(agent: str, action: Any, top: float) -> np.ndarray:
    """A wheels-mode action as a (2,) float array of left and right rim speeds (m/s).

    ``action`` must be two real numbers (a list, tuple or numpy array of ints or floats) that
    are finite and within ``top`` (m/s, ``robot.max_wheel_speed``); anything else (strings,
    complex numbers, booleans, mappings, other shapes) raises ``ValueError`` naming ``agent``.
    """
    if isinstance(action, (str, bytes)) or not isinstance(action, (list, tuple, np.ndarray)):
        raise ValueError(f"wheel action for {agent} must be two numbers (left, right) in m/s, "
                         f"got {action!r}")
    raw = np.asarray(action, dtype=object if not isinstance(action, np.ndarray) else None)
    if raw.shape != (2,):
        raise ValueError(f"wheel action for {agent} must have shape (2,), got {raw.shape}")
    kinds = {np.asarray(v).dtype.kind for v in raw}
    if not kinds <= {"i", "u", "f"} or any(np.ndim(v) for v in raw):
        raise ValueError(f"wheel action for {agent} must be two real numbers (left, right) in "
                         f"m/s, got {action!r}")
    a = raw.astype(float)
    if not np.isfinite(a).all():
        raise ValueError(f"wheel action for {agent} is not finite: {a.tolist()}")
    if (np.abs(a) > top + 1e-6).any():
        raise ValueError(f"wheel action for {agent} {a.tolist()} exceeds the wheel speed "
                         f"limit of {top} m/s")
    return a


def wheel_commands(actions: Mapping[str, Any], index: Mapping[str, int], m: int,
                   top: float) -> np.ndarray:
    """(m, 2) left and right wheel speeds (m/s) from wheels-mode actions; robots without an
    action stand still. Each action is checked by :func:`wheel_action`."""
    wheels = np.zeros((m, 2))
    for agent, action in actions.items():
        wheels[index[agent]] = wheel_action(agent, action, top)
    return wheels
