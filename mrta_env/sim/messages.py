"""The radio's vocabulary: declared message kinds, their payload schemas and sizes, and the
message a receiver gets.

The radio carries bytes: it knows a message's size, never what it means. A
:class:`MessageKind` declares a kind's name, its payload fields (each with a wire type, which
gives its size in bytes), an optional repeated tail (a list of values after a one-byte count)
and the two facts the simulation may read from any message of that kind (``frees_sender``:
receiving one says that the sender holds no task; ``counts_rebids``: its sequence number
names a bidding round, for the re-bid count). The simulation declares
the kinds that the robots' own software sends (:data:`SYSTEM_KINDS`: POSE, HELLO, TASK,
ACCEPT, PERFORMED); each allocator declares its own (in its plug-in under :mod:`policies`),
and the env checks an allocator's payload against its kind's schema before the radio sends it.

Every message has a 4-byte header: kind (uint8), sender id (uint16), sequence number (uint8;
for a bid the bidding round, modulo 256). The system kinds' payloads:

| kind        | payload                                                   | bytes |
|-------------|-----------------------------------------------------------|-------|
| ``POSE``    | x, y, heading, speed, yaw rate (5 x float32)              | 20    |
| ``HELLO``   | none (a robot announces itself at start-up)               | 0     |
| ``TASK``    | task id (uint16), x, y (2 x float32), inspections (uint8) | 11    |
| ``ACCEPT``  | task id (uint16)                                          | 2     |
| ``PERFORMED``| task id (uint16), inspections left (uint8)               | 3     |

In the distributed mode a pose broadcast also carries the task its sender holds (an int16,
:data:`TASK_BEACON_BYTES`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

__all__ = ["ACCEPT", "HEADER_BYTES", "HELLO", "PERFORMED", "POSE", "SYSTEM_KINDS", "TASK",
           "TASK_BEACON_BYTES", "WIRE_TYPES", "Field", "Message", "MessageKind"]

HEADER_BYTES = 4
TASK_BEACON_BYTES = 2  # the held task in a distributed-mode pose broadcast (an int16)
# wire type -> (bytes, whether it holds an index: a whole number >= 0, else a finite number)
WIRE_TYPES: dict[str, tuple[int, bool]] = {
    "uint8": (1, True), "uint16": (2, True), "int16": (2, False), "float32": (4, False),
}


@dataclass(frozen=True)
class Field:
    """One payload field: its ``name`` and ``wire`` type (a key of :data:`WIRE_TYPES`)."""

    name: str
    wire: str

    def __post_init__(self) -> None:
        if self.wire not in WIRE_TYPES:
            raise ValueError(f"field {self.name!r}: unknown wire type {self.wire!r}; known: "
                             f"{', '.join(WIRE_TYPES)}")

    @property
    def bytes(self) -> int:
        """Bytes on air."""
        return WIRE_TYPES[self.wire][0]

    def check(self, where: str, value: Any) -> int | float:
        """``value`` as a plain Python number of this field's type; ValueError naming
        ``where`` and the field otherwise."""
        integral = WIRE_TYPES[self.wire][1]
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{where}: {self.name} must be a number, got {value!r}")
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"{where}: {self.name} must be finite, got {value!r}")
        if not integral:
            return number
        if number != int(number) or number < 0:
            raise ValueError(f"{where}: {self.name} must be an integer >= 0, got {value!r}")
        return int(number)


@dataclass(frozen=True)
class MessageKind:
    """A declared message kind: ``name`` (unique; upper case by convention), the payload
    ``fields`` in order and an optional repeated ``tail`` (a list of values sent after a
    one-byte count, e.g. the task ids of a plan; its payload entry is a tuple).
    ``frees_sender``: a receiver learns from any message of this kind that its sender holds
    no task (a bid for a new task, a report of a finished one). ``counts_rebids``: the
    message's ``seq`` numbers a bidding round, and a second message of the kind in the same
    round from one sender is a re-bid (the ``rebids`` metric; in the ideal mode, where
    messages are only counted, every copy beyond the first of one broadcast)."""

    name: str
    fields: tuple[Field, ...] = ()
    tail: Field | None = None
    frees_sender: bool = False
    counts_rebids: bool = False
    doc: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not self.name or not self.name.isidentifier():
            raise ValueError(f"a message kind needs an identifier as its name, got "
                             f"{self.name!r}")
        names = [f.name for f in self.fields] + ([self.tail.name] if self.tail else [])
        if len(set(names)) != len(names):
            raise ValueError(f"message kind {self.name}: field names repeat: {names}")

    @property
    def field_names(self) -> tuple[str, ...]:
        """The payload's entries in order (the tail's name last)."""
        return tuple(f.name for f in self.fields) + ((self.tail.name,) if self.tail else ())

    def payload_bytes(self, payload: tuple | None = None) -> int:
        """Bytes of the payload (the fixed fields, and the tail's count byte and items when
        there is a tail; ``payload`` None counts an empty tail)."""
        n = sum(f.bytes for f in self.fields)
        if self.tail is not None:
            items = len(payload[-1]) if payload is not None else 0
            n += 1 + items * self.tail.bytes
        return n

    def size(self, payload: tuple | None = None) -> int:
        """Bytes on air: the header and the payload."""
        return HEADER_BYTES + self.payload_bytes(payload)

    def check(self, sender: str, payload: Any) -> tuple:
        """``payload`` as a tuple of plain Python numbers in the schema's shape (the tail a
        tuple); ValueError naming the sender, the kind and the field otherwise."""
        where = f"{self.name} from {sender}"
        shape = ", ".join(self.field_names) + (", ..." if self.tail else "")
        if not isinstance(payload, (tuple, list)) or len(payload) != len(self.field_names):
            raise ValueError(f"{where}: payload is ({shape}), got {payload!r}")
        out: list[Any] = [f.check(where, v) for f, v in zip(self.fields, payload)]
        if self.tail is not None:
            items = payload[-1]
            if not isinstance(items, (tuple, list)):
                raise ValueError(f"{where}: {self.tail.name} must be a tuple, got {items!r}")
            if len(items) > 255:
                raise ValueError(f"{where}: {self.tail.name} holds {len(items)} items; a "
                                 "one-byte count allows 255")
            out.append(tuple(self.tail.check(where, v) for v in items))
        return tuple(out)


@dataclass(frozen=True)
class Message:
    """One message as a receiver gets it: ``kind`` (its kind's name), the ``sender``'s robot
    index, the time it was ``sent`` (s), its ``seq`` number (the bidding round for a bid)
    and its ``payload`` (the kind's fields in order); ``schema`` is the declared kind."""

    kind: str
    sender: int
    sent: float
    payload: tuple
    seq: int = 0
    schema: MessageKind | None = field(default=None, repr=False, compare=False)

    @property
    def size(self) -> int:
        """Bytes on air."""
        if self.schema is None:
            raise ValueError(f"message {self.kind!r} carries no declared kind")
        return self.schema.size(self.payload)

    def field(self, name: str) -> object:
        """The payload entry ``name`` (a field of the kind's schema)."""
        if self.schema is None or name not in self.schema.field_names:
            raise KeyError(f"{self.kind} has no field {name!r}")
        return self.payload[self.schema.field_names.index(name)]


POSE = MessageKind("POSE", tuple(Field(n, "float32") for n in
                                 ("x", "y", "heading", "speed", "yaw_rate")),
                   doc="a robot's GPS pose, speed and yaw rate: the heartbeat")
HELLO = MessageKind("HELLO", doc="a robot announces itself at start-up")
TASK = MessageKind("TASK", (Field("task", "uint16"), Field("x", "float32"),
                            Field("y", "float32"), Field("inspections", "uint8")),
                   doc="a task exists: where, how many inspections")
ACCEPT = MessageKind("ACCEPT", (Field("task", "uint16"),),
                     doc="the sender holds this task (and no other)")
PERFORMED = MessageKind("PERFORMED", (Field("task", "uint16"), Field("left", "uint8")),
                        frees_sender=True,
                        doc="the sender inspected the task; inspections left (0: complete)")
# what the robots' own software sends, whatever their allocator
SYSTEM_KINDS: dict[str, MessageKind] = {k.name: k for k in (POSE, HELLO, TASK, ACCEPT,
                                                            PERFORMED)}
