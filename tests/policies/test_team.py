"""The distributed team (policies.common.team): only robots in play act, each protocol's
messages per window are bounded by its declared budget, and a livelock names the allocator
and its protocols' state (issue 35)."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env import Field, MessageKind
from policies import DistributedTeam, RobotAct, RobotProtocol, RobotView

SHOUT = MessageKind("SHOUT", (Field("n", "uint16"),), frees_sender=False)


class Shouter(RobotProtocol):
    """Sends ``per_act`` messages at every step it is woken for (a storm), or with
    ``every`` (s) only when its timer fires, which it sets ``every`` s ahead."""

    def __init__(self, index: int, m: int, rng: np.random.Generator, per_act: int = 1,
                 budget: int | None = None, every: float | None = None) -> None:
        super().__init__(index, m, rng)
        self.per_act, self.budget, self.every, self.acted = per_act, budget, every, 0

    def act(self, view: RobotView) -> RobotAct:
        self.acted += 1
        if self.every is not None and not view.timer:
            return RobotAct()
        wake = None if self.every is None else view.time + self.every
        return RobotAct(messages=[(SHOUT, (k,), None) for k in range(self.per_act)],
                        wake=wake)

    def window_budget(self, n: int) -> int:
        return super().window_budget(n) if self.budget is None else self.budget


def _env(**kw):
    return mrta_env.parallel_env(num_robots=3, tasks=[{"x": 3.0, "y": 0.0, "inspections": 1}],
                                 motion="kinematic", coordination="distributed",
                                 observation="none", **kw)


def test_a_robot_that_just_failed_does_not_act_or_send():
    # the env returns the observation of a robot at the step it failed in: the team acted
    # for it, and its broadcast raised "corobot_1 is out of play and cannot send"
    team = DistributedTeam(lambda i, t, rng: Shouter(i, len(t.agents), rng, every=0.25),
                           name="shouter")
    env = _env(faults={"schedule": [(1.5, 1)]})
    obs, infos = env.reset(seed=0)
    team.reset(policies.TeamSpec.from_env(env), seed=0)
    while env.world.status[1] != mrta_env.Status.FAILED:
        obs, _, _, _, infos = policies.apply_decision(env, team.decide(obs, infos))
    assert "corobot_1" in obs  # the step that ended it still reports it
    acted = team.robots[1].acted
    decision = team.decide(obs, infos)
    assert team.robots[1].acted == acted
    assert all(msg.sender != "corobot_1" for msg in decision.messages)
    policies.apply_decision(env, decision)  # and the env takes the decision


def test_a_storm_is_held_to_the_declared_budget_and_the_clock_moves():
    # five messages at every step, each waking the teammates: without a bound the clock
    # never moves (a storm); held to 12 per window, the rest wait and time goes on
    team = DistributedTeam(lambda i, t, rng: Shouter(i, len(t.agents), rng, per_act=5,
                                                     budget=12), name="shouter")
    env = _env(max_time=5.0)
    policies.rollout(env, team, seed=0)
    assert env.world.time == 5.0
    assert max(team.peaks) == 12 and all(b == 12 for b in team.budgets)
    assert min(team.held_back()) > 0
    sent = env.world.radio.counts.sent_by_kind["SHOUT"]
    assert sent.sum() <= 3 * 12 * (5.0 / 0.5 + 1)  # at most 12 per robot per window


class Bypass(Shouter):
    """Skips the budget: acts straight through ``step``."""

    def step(self, view: RobotView) -> RobotAct:
        return self.act(view)


def test_a_protocol_that_sends_past_its_budget_anyway_is_a_clear_error():
    from policies.common.team import MessageBudgetError

    team = DistributedTeam(lambda i, t, rng: Bypass(i, len(t.agents), rng, per_act=5,
                                                    budget=12), name="bypass")
    with pytest.raises(MessageBudgetError, match=r"bypass: corobot_\d sent 1[3-5] messages in "
                                                 r"the 0.5 s up to t = .* more than the 12 per "
                                                 r"window its protocol \(Bypass\) declares "
                                                 r"\(SHOUT x 1[3-5]\)"):
        policies.rollout(_env(), team, seed=0, max_steps=100)


def test_every_shipped_protocol_declares_a_budget_its_episodes_stay_within():
    for spec in policies.specs():
        if not spec.distributed:
            continue
        alloc = policies.make_allocator(spec.name)
        env = policies.make_env(alloc, num_robots=5, task_file=mrta_env.worlds.path("t12_w00"),
                                motion="kinematic", coordination="distributed",
                                radio={"loss": 0.2, "latency": 0.1})
        team = policies.as_distributed(alloc)
        m = policies.rollout(env, team, seed=0)
        assert m["end_reason"] == "complete", spec.name
        assert all(p <= b for p, b in zip(team.peaks, team.budgets)), spec.name
        assert team.held_back() == [0] * 5, spec.name  # nothing needed holding back


def test_a_livelock_names_the_messages_the_allocator_and_its_protocols(monkeypatch):
    from mrta_env.sim.guards import LivelockError

    monkeypatch.setattr("mrta_env.api.env.MAX_STILL_STEPS", 200)
    # a protocol that answers every message with one (within its budget, so the env's
    # guard on steps without the clock moving is what stops it)
    monkey = DistributedTeam(lambda i, t, rng: Shouter(i, len(t.agents), rng, budget=10**9),
                             name="shouter")
    with pytest.raises(LivelockError, match=r"SHOUT from corobot_\d x \d+.*allocator shouter "
                                            r"\(corobot_0: Shouter\{'held_back': 0, 'per_act': 1, "
                                            r"'budget': 1000000000, 'every': None, 'acted': "
                                            r"\d+\}"):
        policies.rollout(_env(), monkey, seed=0)
