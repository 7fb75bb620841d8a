"""Checks of the protocol messages an allocator sends in the distributed coordination mode
(:meth:`mrta_env.MRTAParallelEnv.broadcast`): the kind and the payload's shape and numbers."""

from __future__ import annotations

import math
from typing import Any

from ..sim.distributed import ALLOCATOR_KINDS

__all__ = ["check_payload"]


def _number(agent: str, kind: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(
            value, "__float__"):
        raise ValueError(f"{kind} from {agent}: {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{kind} from {agent}: {name} must be finite, got {value!r}")
    return value


def _index(agent: str, kind: str, name: str, value: Any) -> int:
    if isinstance(value, bool) or int(_number(agent, kind, name, value)) != value or value < 0:
        raise ValueError(f"{kind} from {agent}: {name} must be an integer >= 0, got {value!r}")
    return int(value)


def check_payload(agent: str, kind: str, payload: Any) -> tuple:
    """The payload of an allocator's message as plain Python numbers; ValueError naming the
    agent, the kind and the field otherwise."""
    if kind not in ALLOCATOR_KINDS:
        raise ValueError(f"{agent} may send {', '.join(ALLOCATOR_KINDS)} in the distributed "
                         f"mode (its robot sends ACCEPT, PERFORMED, TASK, HELLO itself), "
                         f"not {kind!r}")
    if not isinstance(payload, (tuple, list)):
        raise ValueError(f"{kind} from {agent} needs a payload tuple, got {payload!r}")
    if kind == "PLAN":
        if len(payload) != 2 or not isinstance(payload[1], (tuple, list)):
            raise ValueError(f"PLAN from {agent}: payload is (robot, (task, ...)), got "
                             f"{payload!r}")
        return (_index(agent, kind, "robot", payload[0]),
                tuple(_index(agent, kind, "task", t) for t in payload[1]))
    if len(payload) != 2:
        raise ValueError(f"{kind} from {agent}: payload is (task, value), got {payload!r}")
    return (_index(agent, kind, "task", payload[0]),
            _number(agent, kind, "value", payload[1]))
