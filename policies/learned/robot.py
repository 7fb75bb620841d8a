"""The learned allocator in ``coordination="distributed"``: the same network on every robot,
each scoring from its own belief, its claims settled by bidding rounds over the radio.

Each robot runs :class:`~policies.common.rounds.BidRounds` (the greedy's claim rounds) with
the network's log-probabilities as its bids: a free robot with something to claim builds its
set observation from its own :class:`~mrta_env.BoardView` (tasks it heard of, holders and
inspections it was told, teammates' last broadcast poses and statuses), bids ``BID (task,
log-probability)`` for its most likely task (less :data:`NEARER` per metre of its distance
to the task, so that equal log-probabilities go to the nearer robot, as in the ideal mode),
and the round resolves highest bid first (ties to the lower index), each bid winning unless
a better one took its task: the rule the ideal mode applies in one go
(:func:`policies.learned.allocator.chain_claims`). A loser re-bids its next most likely task
not taken. A network with queue actions (:attr:`~policies.learned.net.SetNet.queue`) cuts
the robot's preferences at the first of waiting and its queue actions (held tasks): it bids
only the tasks it prefers to both. When waiting (or a queue action) is the robot's most
likely action it takes no part in rounds (it answers them with a pass, so nobody waits for
it) and looks again at its next message, event, or after :data:`RECHECK` s. A lost bid or
ACCEPT can leave two robots claiming one task: a conflict that the world resolves at the
task (the later one is refused and becomes free again; it re-bids).

The ideal mode's endgame rule (``retire_idle``, :mod:`policies.learned.endgame`) is not
run here: a robot retires only when it can inspect nothing more (the env's rule). Each robot
applying it to itself from its own belief was measured and left out: in physics at loss 0 it
saved 9% (10 and 20 robots x 12 and 18 tasks: 89.2 against 97.6 s), but with loss 0.2 and
latency 0.1 s it stranded a task (5 robots, ``t12_w00``): a belief that counts a teammate as
able to inspect a task when it no longer is let a robot that task needed retire, and a
retired robot cannot come back.

The protocol reads nothing but its ``RobotView``; messages: ``BID`` (declared in
:mod:`policies.common.messages`) and the robots' own ACCEPT and PERFORMED.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..common.protocol import RobotAct, RobotView
from ..common.rounds import BidRounds
from ..interface import TeamSpec
from .net import SetNet
from .sets import build_sets

__all__ = ["FLOOR", "NEARER", "RECHECK", "LearnedRobot", "learned_robot"]

RECHECK = 2.0  # s: a robot that chose to wait looks again after this long at the latest
FLOOR = -1e30  # the bid value standing for "invalid" (a float32 on the wire)
NEARER = 1e-6  # per m: a bid's tie-break by distance (below 3e-5 over the arena's diagonal)


class LearnedRobot(BidRounds):
    """One robot's protocol: bidding rounds valued by the set network's log-probabilities
    from this robot's belief."""

    maximize = True

    def __init__(self, net: SetNet, index: int, m: int, rng: np.random.Generator,
                 wait_bias: float | None = None) -> None:
        super().__init__(index, m, rng)
        self.net = net
        # the decoding constant for this team (None: the network's for m robots)
        self.wait_bias = net.bias_for(m) if wait_bias is None else float(wait_bias)
        self._seen: tuple[int, float] | None = None
        self._logp = np.zeros(0)

    def log_probs(self, view: RobotView) -> np.ndarray:
        """(n + 1,) this robot's log-probabilities (0 = wait) from its own belief."""
        key = (id(view.board), view.time)
        if self._seen != key:
            obs = build_sets(view.board, view.mask[None, :], np.array([self.index]),
                             queue=self.net.queue)
            self._logp = self.net.log_probs(obs, self.wait_bias)[0]
            if self.net.queue:
                # a queue action (a held task) is carried out as waiting: the robot's
                # preferences end at the first of waiting and its queue actions
                mask = np.asarray(view.mask, dtype=bool)
                floor = max(self._logp[0], float(np.max(self._logp[1:][~mask],
                                                        initial=-np.inf)))
                self._logp = self._logp.copy()
                self._logp[1:][~mask | (self._logp[1:] < floor)] = -np.inf
                self._logp[0] = floor
            self._seen = key
        return self._logp

    def values(self, view: RobotView) -> np.ndarray:
        """(n,) the bids: the log-probabilities less :data:`NEARER` per metre of this
        robot's distance to the task (so that equal log-probabilities, such as the 0 of a
        robot whose only valid action is one task, go to the nearer robot, as the ideal
        mode's chain breaks such ties), :data:`FLOOR` for an invalid task."""
        lp = self.log_probs(view)[1:]
        b = view.board
        gap = np.hypot(*(np.asarray(b.task_xy, dtype=float)
                         - np.asarray(b.poses[self.index, :2], dtype=float)).T)
        return np.where(np.isfinite(lp), lp - NEARER * gap, FLOOR)

    def act(self, view: RobotView) -> RobotAct:
        if view.free and view.mask.any():
            lp = self.log_probs(view)
            if int(np.argmax(lp)) == 0 and self.mine is None:
                # waiting is my most likely action: stay out of the rounds for now
                act = super().act(replace(view, mask=np.zeros_like(view.mask)))
                if act.wake is None:
                    act.wake = self.later(view, RECHECK)
                return act
        return super().act(view)


def learned_robot(allocator: object, index: int, team: TeamSpec, rng: np.random.Generator
                  ) -> LearnedRobot:
    """Robot ``index``'s protocol (the spec's robot factory): the allocator's network, which
    must be a version 2 one (TypeError for version 1, which runs in the ideal mode only)."""
    net = getattr(allocator, "net", None)
    if not isinstance(net, SetNet):
        raise TypeError("learned[version=1] has no distributed protocol; it runs only with "
                        "coordination='ideal' (version 2, the default, runs in both)")
    return LearnedRobot(net, index, len(team.agents), rng,
                        wait_bias=getattr(allocator, "wait_bias", None))
