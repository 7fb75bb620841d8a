"""The env's public extras beyond the PettingZoo API: each agent's view of the task board,
commands (retire, fail), the radio (broadcast, set_timer) and the episode's metrics and
inspection log.

:class:`EnvExtras` is a base of :class:`~mrta_env.api.env.MRTAParallelEnv` and works on its
state (``world``, ``agent_index``, the board view of the current decision); it is not used on
its own. Times in s.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..sim.tasks import AllocationRuleError
from ..sim.views import BoardView
from .messages import check_payload
from .metrics import episode_metrics

__all__ = ["EnvExtras"]


class EnvExtras:
    """Board views, commands, messages and metrics of a :class:`MRTAParallelEnv`."""

    def board_view(self, agent: str) -> BoardView:
        """What ``agent`` knows of the task board at the current decision: task positions,
        remaining inspections, holders, who inspected what, every robot's GPS pose and
        status, the events since the previous step (see :class:`BoardView`).

        With ``coordination="ideal"`` every agent's view is the truth and the same object;
        with ``coordination="distributed"`` it is the robot's own belief
        (:func:`mrta_env.sim.views.belief_view`: the tasks it heard of, the holders and
        inspections it was told, its teammates' last broadcast poses), so ask per agent and
        do not assume two agents' views are equal."""
        self._check_agent(agent)
        if self._board is None:
            raise RuntimeError("call reset() before board_view()")
        if self.world.net is None:
            return self._board
        return self._belief_of(self.agent_index[agent])

    def retire(self, agent: str) -> None:
        """Terminate a free robot's controller (its schedule is done): it is out of play at
        the next step (with ``agent_set="shrinking"`` it leaves ``agents`` there) and its
        clock stops now."""
        self._check_agent(agent)
        try:
            self.world.retire(self.agent_index[agent])
        except AllocationRuleError as exc:
            raise ValueError(f"{agent}: {exc}") from None

    def fail(self, agent: str) -> None:
        """Break ``agent``'s robot down now (a failure, as the ``faults`` section schedules
        them): it stops, sends nothing and leaves ``agents`` at the next step; in the ideal
        mode the task it held is released at once, in the distributed mode when its
        teammates miss its heartbeat."""
        self._check_agent(agent)
        try:
            self.world.fail(self.agent_index[agent])
        except AllocationRuleError as exc:
            raise ValueError(f"{agent}: {exc}") from None

    def broadcast(self, agent: str, kind: str, copies: int = 1, payload: tuple | None = None,
                  seq: int | None = None) -> None:
        """A protocol message from ``agent`` to every teammate in play (kinds and payloads:
        :mod:`mrta_env.sim.radio`).

        Ideal coordination: ``copies`` messages of ``kind`` (BID, ACCEPT, PERFORMED, TASK,
        PRICE) are only counted, for the message and byte metrics (a BID beyond the first of
        a decision counts as a re-bid). Distributed coordination: one real message, sent now,
        of an allocator's own kind (BID, PRICE, PLAN; the robots' software sends ACCEPT,
        PERFORMED, TASK and HELLO itself) with its ``payload`` (BID: ``(task, value)``;
        PRICE: ``(task, price)``; PLAN: ``(robot, (task, ...))``) and optional ``seq`` (the
        bidding round of a BID); it reaches the teammates' ``infos[agent]["inbox"]``
        subject to loss, latency and range."""
        self._check_agent(agent)
        w, i = self.world, self.agent_index[agent]
        if w.net is None:
            if isinstance(copies, bool) or not isinstance(copies, (int, np.integer)):
                raise ValueError(f"broadcast from {agent}: copies must be a whole number >= 0, "
                                 f"got {copies!r}")
            try:
                w.radio.broadcast(kind, i, w.alive, int(copies))
            except ValueError as exc:
                raise ValueError(f"broadcast from {agent}: {exc}") from None
            if kind == "BID" and copies > 1:
                w.rebids[i] += int(copies) - 1
            return
        if not w.alive[i]:
            raise ValueError(f"{agent} is out of play and cannot send")
        w.send_protocol(kind, i, check_payload(agent, kind, payload), seq)

    def set_timer(self, agent: str, at: float) -> None:
        """Distributed coordination: wake ``agent``'s allocator at simulation time ``at``
        (s; ``inf`` cancels): a step returns then, with ``infos[agent]["timer"]`` True."""
        self._check_agent(agent)
        if self.world.net is None:
            raise ValueError("set_timer is for coordination='distributed'")
        at = float(at)
        if not (at == at):
            raise ValueError(f"timer for {agent} must be a time in s, got {at!r}")
        self.world.net.set_timer(self.agent_index[agent], at)

    def metrics(self) -> dict[str, Any]:
        """Completion time and per-robot metrics of the episode so far (see
        :mod:`mrta_env.api.metrics`)."""
        return episode_metrics(self.world, self.possible_agents)

    @property
    def inspections(self) -> list[tuple[float, str, int]]:
        """Log of inspections: ``(time s, agent, task id)`` in the order they happened."""
        return [(t, self.possible_agents[r], k) for t, r, k in self.world.inspections]
