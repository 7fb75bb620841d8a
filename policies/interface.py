"""The allocator interface: one decision method, in the spirit of stable-baselines3's
``predict``.

An allocator is any object with ``reset(team, seed)`` and ``decide(observations, infos) ->
Decision`` (the :class:`Allocator` protocol); scripted and learned allocators are
interchangeable, and :func:`policies.rollout` only calls these two methods (and, when the
allocator has them, the declared hooks of :class:`HasRules`).

An allocator sees only what the robots would know: the observations (with their action masks),
and ``infos[agent]["board"]``, the shared task list and the robots' GPS poses (each robot's
own, standing for the poses teammates broadcast; a bidder only ever uses its own). It never
touches ``env.world``. The protocol messages it would send are returned in the
:class:`Decision` (as :class:`Broadcast`\\ s of declared :class:`~mrta_env.MessageKind`\\ s),
and the caller counts or sends them through ``env.broadcast``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from mrta_env import MessageKind

__all__ = ["Allocator", "Broadcast", "Claims", "Decision", "HasRules", "TeamSpec"]


class Claims(Mapping[str, int]):
    """A decision's claims kept as an array: ``assignment`` (m,) the task id each of the
    team's ``agents`` claims (-1: none), read as the env's action dict ``{agent: task + 1}``
    of the claiming agents only when the env steps (a read-only mapping)."""

    __slots__ = ("_agents", "_assignment", "_claiming")

    def __init__(self, agents: tuple[str, ...], assignment: np.ndarray) -> None:
        self._agents = agents
        self._assignment = np.asarray(assignment, dtype=np.int64)
        self._claiming = np.flatnonzero(self._assignment >= 0)

    @property
    def assignment(self) -> np.ndarray:
        """(m,) task id per agent of the team, -1 for none (read-only copy)."""
        return self._assignment.copy()

    def __getitem__(self, agent: str) -> int:
        i = self._agents.index(agent) if agent in self._agents else -1
        if i < 0 or self._assignment[i] < 0:
            raise KeyError(agent)
        return int(self._assignment[i]) + 1

    def __iter__(self) -> Iterator[str]:
        agents = self._agents
        return (agents[i] for i in self._claiming.tolist())

    def __len__(self) -> int:
        return len(self._claiming)

    def items(self) -> Any:  # a fast path for the env's loop over the claims
        agents, assignment = self._agents, self._assignment
        return [(agents[i], int(assignment[i]) + 1) for i in self._claiming.tolist()]

    def __repr__(self) -> str:
        return f"Claims({dict(self.items())!r})"


@dataclass(frozen=True)
class Broadcast:
    """``copies`` broadcasts of a message of ``kind`` (a declared
    :class:`~mrta_env.MessageKind`: a system kind such as ``mrta_env.sim.messages.ACCEPT``,
    or an allocator's own) sent by agent ``sender``. In the distributed mode a message is a
    real one: ``copies`` is 1 and it carries its ``payload`` and ``seq``."""

    sender: str
    kind: MessageKind
    copies: int = 1
    payload: tuple | None = None
    seq: int | None = None


@dataclass(frozen=True)
class Decision:
    """What an allocator decided at one decision point.

    ``actions``: ``{agent: action}`` (0 = no new assignment, k = claim task k - 1); agents left
    out take action 0 (any mapping: the scripted allocators give :class:`Claims`, their
    assignment array read as that mapping only when the env steps). ``messages``: the protocol
    broadcasts this decision cost. ``retire``: free agents whose controller terminates now
    (their schedule is done). ``timers``: when to wake each agent's protocol (s; distributed
    mode).
    """

    actions: Mapping[str, int] = field(default_factory=dict)
    messages: tuple[Broadcast, ...] = ()
    retire: tuple[str, ...] = ()
    timers: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class TeamSpec:
    """What an allocator may know before an episode: the agent names, the task capacity, the
    robots' top speed (m/s), the inspection dwell time (s), the coordination mode and, for
    the distributed mode, the bidding rounds' collection window (s)."""

    agents: tuple[str, ...]
    max_tasks: int
    speed: float = 0.5
    dwell_time: float = 0.0
    coordination: str = "ideal"
    bid_window: float = 0.5

    @classmethod
    def from_env(cls, env: Any) -> TeamSpec:
        """Read the public attributes of an :class:`mrta_env.MRTAParallelEnv`."""
        cfg = env.config
        return cls(agents=tuple(env.possible_agents), max_tasks=int(env.max_tasks),
                   speed=float(cfg.robot.max_wheel_speed),
                   dwell_time=float(cfg.inspection.dwell_time),
                   coordination=str(cfg.coordination),
                   bid_window=float(cfg.distributed.bid_window))


@runtime_checkable
class Allocator(Protocol):
    """What :func:`policies.rollout` and the evaluation need of an allocator."""

    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        """Start an episode with ``team``; the same seed gives the same decisions."""

    def decide(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> Decision:
        """The claims, messages and retirements for this decision point."""


@runtime_checkable
class HasRules(Protocol):
    """An allocator whose rules the env carries out (every scripted one): ``retire`` says
    when its robots stop (``"when_useless"`` or ``"at_end"``), :meth:`reset_options` how the
    env must run for it (the options of ``env.reset``), and :meth:`stats` what its decisions
    looked like."""

    retire: str

    def reset_options(self) -> dict[str, Any]:
        """The ``env.reset(options=...)`` this allocator's rules need."""

    def stats(self) -> dict[str, float | int]:
        """The episode's decision statistics in plain numbers."""
