"""A team of per-robot protocols behind the one-method allocator interface, for
``coordination="distributed"``: :func:`policies.rollout` wraps any allocator whose plug-in
declares a robot protocol (:attr:`policies.spec.AllocatorSpec.robot`) in a
:class:`DistributedTeam` (:func:`policies.registry.as_distributed`).

Each robot's protocol sees only its own observation (action mask), its own belief
(``infos[agent]["board"]``), the messages it received (``infos[agent]["inbox"]``) and
whether its timer fired; the team collects the claims, messages, timers and retirements.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..interface import Broadcast, Decision, TeamSpec
from .protocol import RobotProtocol, RobotView

__all__ = ["DistributedTeam", "Factory"]

Factory = Callable[[int, TeamSpec, np.random.Generator], RobotProtocol]


class DistributedTeam:
    """One ``factory(index, team, rng)`` protocol per robot."""

    def __init__(self, factory: Factory, name: str = "distributed") -> None:
        self.factory = factory
        self.name = name
        self.robots: list[RobotProtocol] = []
        self.team: TeamSpec | None = None

    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        """One protocol per robot, each with its own seeded generator."""
        self.team = team
        m = len(team.agents)
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(m)]
        self.robots = [self.factory(i, team, rngs[i]) for i in range(m)]

    def decide(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> Decision:
        """Every robot in play handles its step; their acts make one decision."""
        if self.team is None:
            raise RuntimeError(f"{self.name}.reset(team) must be called before decide()")
        actions, messages, timers, retire = {}, [], {}, []
        for i, agent in enumerate(self.team.agents):
            obs, info = observations.get(agent), infos.get(agent)
            if obs is None or info is None:
                continue
            view = RobotView(agent=agent, index=i, time=float(info["board"].time),
                             mask=np.asarray(obs["action_mask"][1:], dtype=bool),
                             board=info["board"], inbox=tuple(info.get("inbox", ())),
                             timer=bool(info.get("timer", False)),
                             bid_window=self.team.bid_window)
            act = self.robots[i].act(view)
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
