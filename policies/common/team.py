"""A team of per-robot protocols behind the one-method allocator interface, for
``coordination="distributed"``: :func:`policies.rollout` wraps any allocator whose plug-in
declares a robot protocol (:attr:`policies.spec.AllocatorSpec.robot`) in a
:class:`DistributedTeam` (:func:`policies.registry.as_distributed`).

Each robot's protocol sees only its own observation (action mask), its own belief
(``infos[agent]["board"]``), the messages it received (``infos[agent]["inbox"]``) and
whether its timer fired; the team collects the claims, messages, timers and retirements.
Only robots in play act: an agent whose own status in its view says it retired or failed
(the env still returns its observation at the step that ended it) does nothing, and sends
nothing. Each robot acts through :meth:`~policies.common.protocol.RobotProtocol.step`, which
holds its messages to its protocol's declared
:meth:`~policies.common.protocol.RobotProtocol.window_budget` per sliding window of
``bid_window`` s; the team counts them again, and more than the budget (a protocol that
overrides ``step``) raises :class:`MessageBudgetError`.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from mrta_env import Status

from ..interface import Broadcast, Decision, TeamSpec
from .protocol import RobotProtocol, RobotView

__all__ = ["DistributedTeam", "Factory", "MessageBudgetError"]

Factory = Callable[[int, TeamSpec, np.random.Generator], RobotProtocol]


class MessageBudgetError(RuntimeError):
    """A robot's protocol sent more messages within one bidding window than its declared
    :meth:`~policies.common.protocol.RobotProtocol.window_budget`; the message names the
    allocator, the robot, the count, the budget, the kinds and the protocol's state."""


class DistributedTeam:
    """One ``factory(index, team, rng)`` protocol per robot. ``budgets`` (per robot) are the
    protocols' window budgets, ``peaks`` the most messages each robot sent within one window
    so far in the episode, :meth:`held_back` the messages its budget held back."""

    def __init__(self, factory: Factory, name: str = "distributed") -> None:
        self.factory = factory
        self.name = name
        self.robots: list[RobotProtocol] = []
        self.team: TeamSpec | None = None
        self._sent: list[deque[tuple[float, str]]] = []  # per robot: (time s, kind) sent
        self.budgets: list[int] = []
        self.peaks: list[int] = []

    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        """One protocol per robot, each with its own seeded generator."""
        self.team = team
        m = len(team.agents)
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(m)]
        self.robots = [self.factory(i, team, rngs[i]) for i in range(m)]
        self._sent = [deque() for _ in range(m)]
        self.budgets = [int(r.window_budget(team.max_tasks)) for r in self.robots]
        self.peaks = [0] * m

    def decide(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> Decision:
        """Every robot in play handles its step; their acts make one decision."""
        if self.team is None:
            raise RuntimeError(f"{self.name}.reset(team) must be called before decide()")
        actions, messages, timers, retire = {}, [], {}, []
        for i, agent in enumerate(self.team.agents):
            obs, info = observations.get(agent), infos.get(agent)
            if obs is None or info is None:
                continue
            board = info["board"]
            if int(board.status[i]) > Status.INSPECTING:  # it retired or failed: it is off
                continue
            view = RobotView(agent=agent, index=i, time=float(board.time),
                             mask=np.asarray(obs["action_mask"][1:], dtype=bool),
                             board=board, inbox=tuple(info.get("inbox", ())),
                             timer=bool(info.get("timer", False)),
                             bid_window=self.team.bid_window)
            act = self.robots[i].step(view)
            if act.messages:
                self._count(i, view.time, [kind.name for kind, _, _ in act.messages])
            if act.claim >= 0:
                actions[agent] = act.claim + 1
            messages += [Broadcast(agent, kind, 1, payload, seq)
                         for kind, payload, seq in act.messages]
            if act.wake is not None:
                timers[agent] = act.wake
            if act.retire and act.claim < 0:
                retire.append(agent)
        return Decision(actions=actions, messages=tuple(messages), retire=tuple(retire),
                        timers=timers)

    def _count(self, robot: int, now: float, kinds: list[str]) -> None:
        """Count ``robot``'s messages sent at ``now`` (s) and check its window budget."""
        assert self.team is not None
        sent = self._sent[robot]
        sent.extend((now, kind) for kind in kinds)
        start = now - self.team.bid_window + 1e-9
        while sent and sent[0][0] < start:
            sent.popleft()
        budget = self.budgets[robot]
        self.peaks[robot] = max(self.peaks[robot], len(sent))
        if len(sent) > budget:
            kinds_sent = ", ".join(f"{k} x {c}" for k, c in Counter(k for _, k in sent)
                                   .most_common())
            raise MessageBudgetError(
                f"{self.name}: {self.team.agents[robot]} sent {len(sent)} messages in the "
                f"{self.team.bid_window:g} s up to t = {now!r} s, more than the "
                f"{budget} per window its protocol ({type(self.robots[robot]).__name__}) "
                f"declares ({kinds_sent}): a message storm; its state: "
                f"{self.robots[robot].state()}")

    def held_back(self) -> list[int]:
        """Per robot: the messages over its window budget that were not sent."""
        return [int(getattr(r, "held_back", 0)) for r in self.robots]

    def describe(self) -> str:
        """Every robot's protocol state in one line (for error messages)."""
        if self.team is None:
            return f"{self.name} (not reset)"
        return "; ".join(f"{a}: {type(r).__name__}{r.state()}"
                         for a, r in zip(self.team.agents, self.robots))
