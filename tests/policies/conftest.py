"""Helpers for the allocator tests: hand-made decision points without physics."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_env import BoardView, Event, Status
from policies import TeamSpec


def board_point(robot_xy, task_xy, remaining=None, *, status=None, task=None, assigned=None,
                inspected=None, on_board=None, events=(), time=0.0, more_arrivals=False):
    """(observations, infos, team) of a decision point with robots at ``robot_xy`` and tasks at
    ``task_xy``; by default every robot is free and every task needs one inspection."""
    rxy = np.asarray(robot_xy, float).reshape(-1, 2)
    txy = np.asarray(task_xy, float).reshape(-1, 2)
    m, n = len(rxy), len(txy)
    remaining = np.ones(n, np.int64) if remaining is None else np.asarray(remaining, np.int64)
    status = np.full(m, Status.FREE, np.int64) if status is None else np.asarray(status)
    task = np.full(m, -1, np.int64) if task is None else np.asarray(task, np.int64)
    assigned = np.full(n, -1, np.int64) if assigned is None else np.asarray(assigned)
    inspected = np.zeros((m, n), bool) if inspected is None else np.asarray(inspected, bool)
    on_board = remaining > 0 if on_board is None else np.asarray(on_board, bool)
    board = BoardView(
        time=time, task_xy=np.where(on_board[:, None], txy, 0.0), required=remaining.copy(),
        remaining=remaining, on_board=on_board, complete=~on_board & (remaining == 0),
        assigned=assigned, inspected=inspected,
        poses=np.column_stack([rxy, np.zeros(m)]), status=status, task=task,
        events=tuple(Event(*e) for e in events), more_arrivals=more_arrivals)
    agents = tuple(f"corobot_{i}" for i in range(m))
    claim = (status == Status.FREE)[:, None] & on_board[None, :] & (assigned < 0)[None, :]
    claim &= ~inspected
    obs, infos = {}, {}
    for i, a in enumerate(agents):
        mask = np.concatenate([[1], claim[i]]).astype(np.int8)
        obs[a] = {"observation": np.zeros(1, np.float32), "action_mask": mask}
        infos[a] = {"board": board}
    return obs, infos, TeamSpec(agents=agents, max_tasks=n, speed=1.0)


def decide(allocator, obs, infos, team, seed=0):
    """Reset ``allocator`` for ``team`` and decide once."""
    allocator.reset(team, seed=seed)
    return allocator.decide(obs, infos)


def counts(decision):
    """``{(agent, kind name): copies}`` of a decision's messages."""
    out = {}
    for msg in decision.messages:
        key = (msg.sender, msg.kind.name)
        out[key] = out.get(key, 0) + msg.copies
    return out


def message_counts(decision):
    """``{kind name: copies}`` of a decision's messages."""
    out = {}
    for msg in decision.messages:
        out[msg.kind.name] = out.get(msg.kind.name, 0) + msg.copies
    return out


class Kit:
    """The helpers above, handed to tests by the ``kit`` fixture."""

    board_point = staticmethod(board_point)
    decide = staticmethod(decide)
    counts = staticmethod(counts)
    message_counts = staticmethod(message_counts)


@pytest.fixture
def kit() -> type[Kit]:
    return Kit
