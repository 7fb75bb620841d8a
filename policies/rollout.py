"""Run one episode of an allocator in an environment."""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

from mrta_env.sim.guards import ProgressError

from .interface import Allocator, Decision, TeamSpec
from .registry import as_distributed, reset_options, spec_of

if TYPE_CHECKING:
    from mrta_env import MRTAParallelEnv

__all__ = ["RuleWarning", "UnsupportedScenarioError", "apply_decision", "check_env",
           "check_scenario", "check_task_actions", "describe", "rollout", "send",
           "with_boards"]


class RuleWarning(UserWarning):
    """The env does not run as the allocator's rules need (for example a wrapper dropped the
    reset options, so that the env retires useless robots while the allocator keeps them
    running to the end)."""


class UnsupportedScenarioError(ValueError):
    """The env's world uses a scenario feature (priorities, deadlines) that the allocator does
    not declare it handles (:attr:`policies.spec.AllocatorSpec.handles`)."""


def check_scenario(env: MRTAParallelEnv, allocator: Allocator) -> None:
    """Refuse, naming the allocator and the features, an allocator that does not declare it
    handles every scenario feature of ``env``'s world (``env.scenario_features``): its spec's
    ``handles`` for a registered allocator, else its own ``handles`` attribute (none: it
    handles only the thesis's world)."""
    features = frozenset(getattr(env, "scenario_features", frozenset()))
    if not features:
        return
    found = spec_of(allocator)
    name = found.name if found is not None else getattr(allocator, "name",
                                                        type(allocator).__name__)
    handles = found.handles if found is not None else frozenset(
        getattr(allocator, "handles", frozenset()))
    missing = sorted(features - handles)
    if missing:
        raise UnsupportedScenarioError(
            f"allocator {name} does not handle the scenario feature(s) "
            f"{', '.join(map(repr, missing))} of this world (it declares handles="
            f"{sorted(handles)}); run it on a world without them, or declare and implement "
            "them in its AllocatorSpec (docs/adding-an-allocator.md)")


def check_env(env: MRTAParallelEnv, allocator: Allocator) -> list[str]:
    """After ``env.reset``: the allocator's rules (:func:`policies.registry.reset_options`)
    that the env's episode does not follow, each as ``"key: the env has X, allocator needs
    Y"``."""
    out = []
    world = getattr(env, "world", None)
    for key, want in reset_options(allocator).items():
        have = getattr(world, key, want)
        if have != want:
            out.append(f"{key}: the env has {have!r}, {allocator!r} needs {want!r}")
    return out


def with_boards(env: MRTAParallelEnv, infos: dict[str, dict]) -> dict[str, dict]:
    """``infos`` as the allocators read them: with ``infos="numeric"`` the env's infos carry
    no board, so each agent's gets ``"board": env.board_view(agent)``; others pass as is."""
    if all("board" in info for info in infos.values()):
        return infos
    return {a: {**info, "board": env.board_view(a)} for a, info in infos.items()}


def send(env: MRTAParallelEnv, decision: Decision) -> None:
    """The decision's protocol messages through ``env.broadcast_all`` (counted in the ideal
    mode, sent in the distributed one) and its timers through ``env.set_timer``."""
    if decision.messages:
        env.broadcast_all(decision.messages)
    for agent, at in decision.timers.items():
        env.set_timer(agent, at)


def check_task_actions(env: MRTAParallelEnv) -> None:
    """Refuse an env whose actions are not task ids: the allocators' ``Decision.actions`` claim
    task ``a - 1``, which ``observation="features"`` would read as a feature slot."""
    if env.config.action_mode == "allocate" and env.config.observation == "features":
        raise ValueError("the allocators of policies claim tasks by id (action = task + 1); "
                         "observation='features' reads actions as feature slots: build the env "
                         "with observation='none', 'own' or 'full' to run them")


def apply_decision(env: MRTAParallelEnv, decision: Decision
                   ) -> tuple[dict, dict, dict, dict, dict]:
    """Broadcast the messages, retire the agents, then ``env.step`` the actions (task ids + 1;
    an env in the features observation is refused, see :func:`check_task_actions`)."""
    check_task_actions(env)
    return _apply(env, decision)


def _apply(env: MRTAParallelEnv, decision: Decision) -> tuple[dict, dict, dict, dict, dict]:
    send(env, decision)
    for agent in decision.retire:
        env.retire(agent)
    return env.step(decision.actions)


def describe(allocator: Any) -> str:
    """The allocator's name and state for an error message: its ``describe()`` when it has
    one (a :class:`~policies.common.team.DistributedTeam`: every robot's protocol state)."""
    name = getattr(allocator, "name", type(allocator).__name__)
    hook = getattr(allocator, "describe", None)
    return f"{name} ({hook()})" if callable(hook) else str(name)


def rollout(env: MRTAParallelEnv, allocator: Allocator, seed: int | None = None,
            max_steps: int | None = None) -> dict[str, Any]:
    """Run one episode of ``allocator`` (anything with ``reset(team, seed)`` and
    ``decide(observations, infos)``) in ``env`` from ``env.reset(seed=seed)``, with the
    reset options its rules need (:func:`policies.registry.reset_options`: however the env
    was built, one allocator gives one episode); with ``coordination="distributed"``, one
    instance of its protocol per robot (:func:`policies.as_distributed`). Returns
    ``env.metrics()``. The allocator's infos carry each agent's board in either infos mode
    (:func:`with_boards`). After the last step the allocator decides once more so that the
    broadcasts of the final events (the last task-performed signals) are counted; its actions
    are dropped. ``max_steps`` bounds the decision steps (None: until the episode ends).

    An allocator that does not handle a scenario feature of the env's world is refused
    first (:func:`check_scenario`, :class:`UnsupportedScenarioError`). An env that does not
    follow the allocator's rules after the reset (a wrapper that drops
    the reset options) gets a :class:`RuleWarning` naming the rule. When simulated time stops
    (a :class:`~mrta_env.sim.guards.ProgressError`: a protocol livelock, a stalled clock) the
    error is raised again with the allocator's name and its state (each robot's protocol
    state in the distributed mode) added.
    """
    check_task_actions(env)
    check_scenario(env, allocator)
    options = reset_options(allocator)
    observations, infos = env.reset(seed=seed, options=options or None)
    for problem in check_env(env, allocator):
        warnings.warn(problem, RuleWarning, stacklevel=2)
    if env.config.coordination == "distributed":
        allocator = as_distributed(allocator)
    allocator.reset(TeamSpec.from_env(env), seed=seed)
    steps = 0
    while env.agents and (max_steps is None or steps < max_steps):
        decision = allocator.decide(observations, with_boards(env, infos))
        try:
            observations, _, _, _, infos = _apply(env, decision)
        except ProgressError as exc:
            raise type(exc)(f"{exc}; allocator {describe(allocator)}") from exc
        steps += 1
    if not env.agents:
        send(env, allocator.decide(observations, with_boards(env, infos)))
    return env.metrics()
