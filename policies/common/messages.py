"""The message kinds that several allocators' robots send (declared schemas; the radio knows
their sizes, the robots' beliefs only their declared flags). Each plug-in lists the kinds it
uses in its spec (:attr:`policies.spec.AllocatorSpec.messages`).

| kind | payload | bytes |
|------|---------|-------|
| ``BID`` | task id (uint16), value (float32) | 6 |
| ``PLAN`` | robot id (uint16), count (uint8), task ids (uint16 each) | 3 + 2 per task |

``BID``: the bidding rounds of greedy, spatial queue and auction; the online Hungarian's
"I am available"; the Hungarian's plan request (a pass). ``PLAN``: the Hungarian's schedules,
the online Hungarian's assignments.

A ``BID`` with task id ``n`` (the task capacity) is a *pass*: "nothing to bid for". A BID
frees its sender (a bidding robot holds no task) and numbers a bidding round in its ``seq``
(a second BID of a round is a re-bid).
"""

from __future__ import annotations

from mrta_env import Field, MessageKind

__all__ = ["BID", "PLAN"]

BID = MessageKind("BID", (Field("task", "uint16"), Field("value", "float32")),
                  frees_sender=True, counts_rebids=True,
                  doc="a bid for a task (task n: a pass); seq is the bidding round")
PLAN = MessageKind("PLAN", (Field("robot", "uint16"),), tail=Field("tasks", "uint16"),
                   doc="the task list planned for one robot")
