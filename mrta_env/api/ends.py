"""Terminations and truncations after a step (the env docstring's Episode End), from the
world's state alone."""

from __future__ import annotations

from collections.abc import Mapping

from ..sim.core import World

__all__ = ["episode_ends"]


def episode_ends(world: World, acting: list[str], agent_index: Mapping[str, int],
                 agent_set: str, cut: bool = False) -> tuple[dict[str, bool], dict[str, bool]]:
    """Terminations and truncations of the ``acting`` agents (``agent_index``: agent -> robot
    index) after a step: every agent terminates when the episode is finished; otherwise,
    with ``agent_set="shrinking"``, each robot out of play terminates alone. A truncated
    episode (the clock reached ``max_time``, or ``cut``: the env's ``max_cycles`` steps are
    done) truncates every agent not terminated."""
    w = world
    finished = w.finished
    truncated = (w.truncated or cut) and not finished
    if agent_set == "constant" or finished:
        term = dict.fromkeys(acting, bool(finished))
    else:
        alive, index = w.alive.tolist(), agent_index
        term = {a: not alive[index[a]] for a in acting}
    if not truncated:
        return term, dict.fromkeys(acting, False)
    return term, {a: not term[a] for a in acting}
