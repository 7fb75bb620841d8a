"""One robot's allocator in ``coordination="distributed"``: what it sees, what it does.

A :class:`RobotProtocol` is a set of handlers run by its robot alone: at every step the robot
was woken for (a message, its timer, its own event), :meth:`RobotProtocol.act` gets a
:class:`RobotView` — its own action mask, its belief of the board (the same shape as the
ideal mode's board view, built only from what it received), the messages since its last
step, whether its timer fired — and returns a :class:`RobotAct`: a claim or nothing, the
messages to broadcast, when to wake it next. It never sees another robot's belief or the
simulator's truth.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from mrta_env import BoardView, Message, MessageKind, Status

__all__ = ["RobotAct", "RobotProtocol", "RobotView"]


@dataclass(frozen=True)
class RobotView:
    """What robot ``index`` (agent ``agent``) knows at one step: ``time`` (s), ``mask`` (n,)
    bool the tasks it may claim now (by its belief), ``board`` its belief view, ``inbox``
    the messages received since its last step, ``timer`` whether the timer it set fired,
    ``bid_window`` (s) the collection window of a bidding round."""

    agent: str
    index: int
    time: float
    mask: np.ndarray
    board: BoardView
    inbox: tuple[Message, ...]
    timer: bool
    bid_window: float

    @property
    def free(self) -> bool:
        """The robot has no task."""
        return int(self.board.status[self.index]) == Status.FREE

    @property
    def xy(self) -> np.ndarray:
        """(2,) own GPS position (m)."""
        return self.board.poses[self.index, :2]

    def teammates_in_play(self) -> np.ndarray:
        """(m,) bool: teammates this robot believes in play (not itself)."""
        alive = self.board.status <= Status.INSPECTING
        alive[self.index] = False
        return alive

    def teammates_free(self) -> np.ndarray:
        """(m,) bool: teammates this robot believes in play and free (not itself)."""
        return self.teammates_in_play() & (self.board.status == Status.FREE)


@dataclass
class RobotAct:
    """What a robot does at a step: ``claim`` a task id (-1: none), broadcast ``messages``
    (``(kind, payload, seq)`` triples of its allocator's own declared kinds), be woken at
    ``wake`` (s; None: keep the timer as it is, ``inf``: cancel it), ``retire`` (its
    controller terminates: only when free)."""

    claim: int = -1
    messages: list[tuple[MessageKind, tuple, int | None]] = field(default_factory=list)
    wake: float | None = None
    retire: bool = False


class RobotProtocol(ABC):
    """Base of the per-robot protocols; :meth:`reset` starts an episode.

    Every protocol declares how many messages it may send within one bidding window
    (:meth:`window_budget`), and :meth:`step`, which the team calls, holds it to that: the
    messages of an act beyond the budget are held back (not sent, as if lost, which every
    protocol must survive anyway; counted in ``held_back``) and the robot is woken when the
    window has room again. A protocol that answers messages with messages (a storm) thus
    cannot keep the clock from moving; :class:`~policies.common.team.DistributedTeam`
    checks the budget again and raises for a protocol that sends past it anyway."""

    def __init__(self, index: int, m: int, rng: np.random.Generator) -> None:
        self.index = index
        self.m = m
        self.rng = rng
        self.held_back = 0  # messages over the window budget, not sent
        self._sent: deque[float] = deque()  # times (s) of the messages sent, newest last

    @abstractmethod
    def act(self, view: RobotView) -> RobotAct:
        """Handle one step (messages, timer, own events) and say what to do."""

    def step(self, view: RobotView) -> RobotAct:
        """:meth:`act`, held to the window budget (see the class docstring)."""
        act = self.act(view)
        sent = self._sent
        start = view.time - view.bid_window + 1e-9
        while sent and sent[0] < start:
            sent.popleft()
        if not act.messages:
            return act
        room = max(int(self.window_budget(len(view.mask))) - len(sent), 0)
        over = len(act.messages) - room
        act.messages = act.messages[:room]
        sent.extend([view.time] * len(act.messages))
        if over > 0:  # wake when the oldest message leaves the window
            self.held_back += over
            free_at = (sent[0] if sent else view.time) + view.bid_window
            act.wake = free_at if act.wake is None else min(act.wake, free_at)
        return act

    def window_budget(self, n: int) -> int:
        """The most messages this robot ever needs to send within one bidding window
        (``bid_window`` s, a sliding window) in a team of :attr:`m` robots with ``n`` task
        slots. The default, ``2 (m + n) + 8``, is generous for a protocol that speaks about
        once per window per task or teammate; a protocol that speaks more (a leader
        broadcasting everyone's plan) declares its own."""
        return 2 * (self.m + n) + 8

    def state(self) -> dict[str, object]:
        """A short summary of this robot's protocol state (its public plain attributes, the
        sizes of its containers), for error messages."""
        out: dict[str, object] = {}
        for key, value in vars(self).items():
            if key.startswith("_") or key in ("rng", "index", "m"):
                continue
            if isinstance(value, (bool, int, float, str)) or value is None:
                out[key] = value
            elif isinstance(value, (dict, list, tuple, set, frozenset)):
                out[key] = f"{type(value).__name__} of {len(value)}"
        return out

    @staticmethod
    def later(view: RobotView, seconds: float) -> float:
        """The time ``seconds`` after now (s)."""
        return view.time + seconds if math.isfinite(seconds) else math.inf
