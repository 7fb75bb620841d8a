"""The per-agent ``infos`` of the env, in its two forms (``infos="full"`` or ``"numeric"``).

``"full"`` (default) is for people and scripted allocators: the status as a word, the shared
:class:`~mrta_env.sim.views.BoardView` and the reward terms as a dict. ``"numeric"`` is for
libraries that turn infos into tensors (TorchRL builds specs from the first reset's infos):
every value is a number or a numpy array whose shape never changes during an episode, and
the keys are the same at every reset and step.

| key | full | numeric | meaning, unit |
|-----|------|---------|---------------|
| ``pose`` | (3,) float | (3,) float | own GPS x, y (m), heading (rad) |
| ``status`` | word: free, assigned, inspecting, retired, failed | int code 0-4 | :class:`Status` |
| ``task`` | int | int | task id held, -1 none |
| ``in_play`` | bool | bool | the robot has neither retired nor failed |
| ``time`` | float | float | simulation time, s |
| ``reward_terms`` | dict term -> count | (4,) float, :data:`REWARD_TERMS` order | s, count |
| ``invalid_action`` | int | int | masked claims ignored this step |
| ``claim_lost`` | bool | bool | a nearer robot won this robot's claim |
| ``board`` | :class:`BoardView` | absent: ``env.board_view(agent)`` | the task board (1) |
| ``slots`` | (k_tasks,) int | (k_tasks,) int | features only: task id per slot, -1 empty |
| ``inbox`` | tuple of ``Message`` | (refused) | distributed only: messages received (2) |
| ``timer`` | bool | (refused) | distributed only: the robot's timer fired this step |

(1) in ``coordination="distributed"``, the robot's own belief. (2) since the last step,
:class:`mrta_env.sim.radio.Message`; the distributed mode needs ``infos="full"``.

(:class:`Status` is :class:`mrta_env.sim.records.Status`.)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..sim.records import IN_PLAY, Status
from ..sim.views import BoardView
from .rewards import TERMS

__all__ = ["REWARD_TERMS", "STATUS_WORDS", "agent_infos"]

REWARD_TERMS = TERMS  # order of the numeric ``reward_terms`` array


STATUS_WORDS = tuple(s.name.lower() for s in sorted(Status))  # by status code


def agent_infos(agents: Sequence[str], index: Mapping[str, int],
                views: BoardView | Mapping[str, BoardView], counts: Mapping[str, float],
                invalid: Mapping[str, int], lost: Sequence[int], numeric: bool,
                slots: np.ndarray | None = None) -> dict[str, dict[str, Any]]:
    """The infos of ``agents`` for one reset or step (see the module table). ``views``: the
    one board view every agent shares (the truth, ideal mode) or each agent's own (a
    mapping, distributed mode); ``counts``: the step's reward-term counts (empty at reset);
    ``invalid`` masked claims per agent; ``lost`` robot indices whose claim a nearer robot
    won; ``slots`` (m, k) in features mode."""
    if isinstance(views, BoardView):
        return _shared_infos(agents, index, views, counts, invalid, lost, numeric, slots)
    lost_set = set(lost)
    slot_rows = None if slots is None else list(slots.copy())
    term_rows = _term_rows(counts, len(agents)) if numeric else None
    step_counts = dict(counts)
    out: dict[str, dict[str, Any]] = {}
    for k, agent in enumerate(agents):  # distributed: each agent's own view
        i, board = index[agent], views[agent]
        code = int(board.status[i])
        info: dict[str, Any] = {
            "pose": board.poses[i].copy(), "status": code if numeric else STATUS_WORDS[code],
            "task": int(board.task[i]), "in_play": code <= IN_PLAY, "time": float(board.time),
            "reward_terms": term_rows[k] if term_rows is not None else step_counts.copy(),
            "invalid_action": int(invalid.get(agent, 0)), "claim_lost": i in lost_set}
        if not numeric:
            info["board"] = board
        if slot_rows is not None:
            info["slots"] = slot_rows[i]
        out[agent] = info
    return out


def _term_rows(counts: Mapping[str, float], n: int) -> list[np.ndarray]:
    """``n`` numeric ``reward_terms`` rows (:data:`REWARD_TERMS` order), each its own."""
    terms = np.array([float(counts.get(t, 0.0)) for t in REWARD_TERMS])
    return list(np.tile(terms, (n, 1)))


def _shared_infos(agents: Sequence[str], index: Mapping[str, int], board: BoardView,
                  counts: Mapping[str, float], invalid: Mapping[str, int], lost: Sequence[int],
                  numeric: bool, slots: np.ndarray | None) -> dict[str, dict[str, Any]]:
    """:func:`agent_infos` of the ideal mode, where every agent shares ``board``: the team's
    columns are turned into lists once and each agent's dict is built in one comprehension
    (the same keys, in the same order, as the distributed mode's loop)."""
    rows = [index[a] for a in agents]
    poses = list(board.poses.copy())  # row views of one copy: each agent its own row
    codes = board.status.tolist()
    status = codes if numeric else [STATUS_WORDS[c] for c in codes]
    in_play = [c <= IN_PLAY for c in codes]
    held, time = board.task.tolist(), float(board.time)
    term_rows = _term_rows(counts, len(agents)) if numeric else None
    step_counts = dict(counts)
    out = {a: {"pose": poses[i], "status": status[i], "task": held[i], "in_play": in_play[i],
               "time": time,
               "reward_terms": term_rows[k] if term_rows is not None else step_counts.copy(),
               "invalid_action": 0, "claim_lost": False, "board": board}
           for k, (a, i) in enumerate(zip(agents, rows))}
    for agent, n in invalid.items():
        if agent in out:
            out[agent]["invalid_action"] = int(n)
    if lost:
        names = dict(zip(rows, agents))
        for robot in lost:
            if robot in names:
                out[names[robot]]["claim_lost"] = True
    if numeric:  # no board view in numeric infos (the keys before it keep their order)
        for info in out.values():
            del info["board"]
    if slots is not None:
        slot_rows = list(slots.copy())
        for agent, i in zip(agents, rows):
            out[agent]["slots"] = slot_rows[i]
    return out
