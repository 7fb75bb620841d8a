"""The distributed planner's own messages: the team plan a robot acted on (``TEAMPLAN``) and
the tasks a robot has inspected (``INSPECTED``).

``TEAMPLAN``:

| field | wire | what |
|-------|------|------|
| ``first`` | uint16 | the first robot whose list the part carries |
| ``robots`` | uint16 | how many robots' lists it carries |
| ``tasks`` | uint16 tail | for each of those robots: its list's length, then its task ids |

A plan longer than one tail (255 values) goes out in parts, each with whole lists of
consecutive robots (:func:`encode`); a part is applied on its own (:func:`decode`). Size:
4 (header) + 4 + 1 + 2 per value. 20 robots with 96 planned inspections: 241 bytes.
The claim the plan starts with goes out as a ``BID`` (:mod:`policies.common.messages`).

``INSPECTED``: a uint16 tail, every task its sender has inspected (the latest
:data:`TAIL_LIMIT` of them), so that a teammate that missed one of the sender's ``PERFORMED``
reports learns of that inspection from the next ``INSPECTED`` it hears (:func:`inspected`).
Size: 4 (header) + 1 + 2 per task.
"""

from __future__ import annotations

from mrta_env import Field, MessageKind

__all__ = ["INSPECTED", "TAIL_LIMIT", "TEAMPLAN", "decode", "encode", "inspected"]

TEAMPLAN = MessageKind("TEAMPLAN", (Field("first", "uint16"), Field("robots", "uint16")),
                       tail=Field("tasks", "uint16"),
                       doc="a team plan: for robots first.., each list's length then its tasks")
INSPECTED = MessageKind("INSPECTED", (), tail=Field("tasks", "uint16"),
                        doc="every task the sender has inspected (repairs a lost PERFORMED)")
TAIL_LIMIT = 255  # values a tail holds (its count is one byte)


def encode(lists: list[list[int]]) -> list[tuple]:
    """The payloads of a team plan (one ordered task list per robot), in parts of whole
    lists of consecutive robots, each tail at most :data:`TAIL_LIMIT` values (a list longer
    than that is cut to fit: a plan of one robot's 254 next tasks is plenty)."""
    out: list[tuple] = []
    first, values = 0, []
    for r, mine in enumerate(lists):
        entry = [len(mine[:TAIL_LIMIT - 1]), *mine[:TAIL_LIMIT - 1]]
        if len(values) + len(entry) > TAIL_LIMIT:
            out.append((first, r - first, tuple(values)))
            first, values = r, []
        values += entry
    out.append((first, len(lists) - first, tuple(values)))
    return out


def decode(payload: tuple, m: int, n: int) -> dict[int, list[int]]:
    """A received part as ``{robot: its list}`` (ValueError for one that is not a team plan
    part of ``m`` robots and ``n`` task slots)."""
    first, robots, values = int(payload[0]), int(payload[1]), [int(v) for v in payload[2]]
    out: dict[int, list[int]] = {}
    i = 0
    for r in range(first, first + robots):
        if r >= m or i >= len(values):
            raise ValueError(f"a TEAMPLAN part for {m} robots: robots {first}..{first + robots - 1}"
                             f" with {len(values)} values does not fit")
        k = values[i]
        tasks = values[i + 1:i + 1 + k]
        if len(tasks) != k or any(j >= n for j in tasks):
            raise ValueError(f"a TEAMPLAN part: robot {r}'s list of {k} tasks is cut or names "
                             f"a task >= {n}")
        out[r] = tasks
        i += 1 + k
    if i != len(values):
        raise ValueError(f"a TEAMPLAN part has {len(values) - i} values after its lists")
    return out


def inspected(payload: tuple, n: int) -> frozenset[int]:
    """The tasks of a received ``INSPECTED`` payload (ValueError for one that names a task
    outside ``n`` slots)."""
    tasks = frozenset(int(j) for j in payload[0])
    if any(not 0 <= j < n for j in tasks):
        raise ValueError(f"an INSPECTED message names a task outside [0, {n}): "
                         f"{sorted(tasks)}")
    return tasks
