"""Run one episode of an allocator in an environment."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .interface import Allocator, Decision, TeamSpec

if TYPE_CHECKING:
    from mrta_env import MRTAParallelEnv

__all__ = ["apply_decision", "rollout"]


def send(env: MRTAParallelEnv, decision: Decision) -> None:
    """The decision's protocol messages through ``env.broadcast`` (counted in the ideal mode,
    sent in the distributed one) and its timers through ``env.set_timer``."""
    for msg in decision.messages:
        if msg.payload is None:
            env.broadcast(msg.sender, msg.kind, msg.copies)
        else:
            env.broadcast(msg.sender, msg.kind, msg.copies, payload=msg.payload, seq=msg.seq)
    for agent, at in decision.timers.items():
        env.set_timer(agent, at)


def apply_decision(env: MRTAParallelEnv, decision: Decision
                   ) -> tuple[dict, dict, dict, dict, dict]:
    """Broadcast the messages, retire the agents, then ``env.step`` the actions."""
    send(env, decision)
    for agent in decision.retire:
        env.retire(agent)
    return env.step(decision.actions)


def rollout(env: MRTAParallelEnv, allocator: Allocator, seed: int | None = None,
            max_steps: int | None = None) -> dict[str, Any]:
    """Run one episode of ``allocator`` (anything with ``reset(team, seed)`` and
    ``decide(observations, infos)``) in ``env`` from ``env.reset(seed=seed)`` (with
    ``coordination="distributed"``, one instance of its protocol per robot:
    :func:`policies.distributed.as_distributed`); returns
    ``env.metrics()``. After the last step the allocator decides once more so that the
    broadcasts of the final events (the last task-performed signals) are counted; its actions
    are dropped. ``max_steps`` bounds the decision steps (None: until the episode ends).
    """
    observations, infos = env.reset(seed=seed)
    if env.config.coordination == "distributed":
        from .distributed import as_distributed

        allocator = as_distributed(allocator)
    allocator.reset(TeamSpec.from_env(env), seed=seed)
    steps = 0
    while env.agents and (max_steps is None or steps < max_steps):
        decision = allocator.decide(observations, infos)
        observations, _, _, _, infos = apply_decision(env, decision)
        steps += 1
    if not env.agents:
        send(env, allocator.decide(observations, infos))
    return env.metrics()
