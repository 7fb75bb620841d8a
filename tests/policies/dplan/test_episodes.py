"""Distributed-planner episodes: every plan, bid and claim of a robot names only tasks its
belief holds (also when the radio keeps tasks from it), the same seed gives the same episode
under loss, latency and failures, and episodes end."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from policies.common.messages import BID
from policies.dplan import INSPECTED
from policies.dplan.robot import PlannerRobot

# a small board (x m, y m, inspections): episodes of seconds
BOARD = [(-4.0, -3.0, 2), (3.5, -1.0, 3), (-1.5, 4.0, 1), (5.0, 5.0, 2), (0.5, -5.5, 2),
         (-6.0, 2.0, 1)]


def rollout(world, robots, seed=0, **env):
    """A kinematic distributed episode of dplan on a shipped world, or on BOARD (None)."""
    alloc = policies.make_allocator("dplan")
    where = ({"task_file": mrta_env.worlds.path(world)} if world else
             {"tasks": [{"x": x, "y": y, "inspections": k} for x, y, k in BOARD]})
    e = policies.make_env(alloc, num_robots=robots, motion="kinematic",
                          coordination="distributed", **where, **env)
    return e, policies.rollout(e, alloc, seed=seed)


@pytest.fixture
def watched(monkeypatch):
    """Wrap every robot's act: record what it planned, bid and claimed against what its
    view's belief held at that step."""
    seen = {"steps": 0, "claims": 0, "foreign": []}
    act = PlannerRobot.act

    def checked(self, view):
        out = act(self, view)
        known = np.asarray(view.board.on_board, bool)
        named = [int(p[0]) for kind, p, _ in out.messages if kind is BID and p[0] < len(known)]
        if out.claim >= 0:
            named.append(out.claim)
            seen["claims"] += 1
        if self.planner.plan is not None and self._planned_at == view.time \
                and not self._adopted_now:  # a plan made at this step, on this belief
            named += [j for lst in self.planner.plan for j in lst]
        seen["foreign"] += [(view.index, view.time, j) for j in named if not known[j]]
        seen["steps"] += 1
        return out

    monkeypatch.setattr(PlannerRobot, "act", checked)
    return seen


def test_out_of_range_robots_never_plan_or_claim_tasks_they_were_not_told_of(watched):
    # a 2 m radio range: robot 0, the master, announces the tasks, and only robots within
    # 2 m of it ever hear them; the rest must never claim (the truth has the tasks)
    env, m = rollout("t06_w01", 6, radio={"range": 2.0}, max_time=40.0)
    claimers = {e.robot for e in env.world.events if e.kind == "claim"}
    told = {r for r in range(6)
            if env.world.coordination.beliefs.known[r].any()}
    assert watched["steps"] > 0 and not watched["foreign"]
    assert claimers <= told and told != set(range(6))  # some robots were kept in the dark
    assert m["end_reason"] in ("complete", "stranded", "truncated")


def test_under_loss_every_plan_bid_and_claim_is_of_believed_tasks(watched):
    rollout(None, 4, radio={"loss": 0.5, "latency": 0.3}, max_time=200.0)
    assert watched["claims"] > 0 and not watched["foreign"]


def _log(env):
    return [(e.time, e.kind, e.robot, e.task) for e in env.world.events]


def test_the_same_seed_gives_the_same_episode_under_loss_latency_and_failures():
    cfg = dict(radio={"loss": 0.3, "latency": 0.2}, faults={"schedule": [(20.0, 1)]},
               max_time=300.0)
    a_env, a = rollout(None, 4, seed=3, **cfg)
    b_env, b = rollout(None, 4, seed=3, **cfg)
    assert _log(a_env) == _log(b_env) and a == b
    _, c = rollout(None, 4, seed=4, **cfg)
    assert c["messages_lost"] != a["messages_lost"]  # another seed: another radio


@pytest.mark.parametrize("env", [
    {"radio": {"loss": 0.5}},
    {"radio": {"latency": 1.0}},
    {"radio": {"loss": 0.2}, "faults": {"schedule": [(5.0, 0), (10.0, 2)]}},
    {"radio": {"range": 3.0}},
])
def test_episodes_end(env):
    e, m = rollout(None, 4, max_time=400.0, **env)
    assert not e.agents
    assert m["end_reason"] in ("complete", "stranded", "truncated")
    if m["end_reason"] == "complete":
        assert m["all_tasks_complete"]


def test_at_loss_0_2_with_a_failure_every_task_completes():
    _, m = rollout(None, 5, radio={"loss": 0.2}, faults={"schedule": [(10.0, 1)]})
    assert m["all_tasks_complete"] and m["end_reason"] == "complete"


def test_its_ideal_mode_is_lookahead():
    def ideal(name):
        alloc = policies.make_allocator(name)
        e = policies.make_env(alloc, num_robots=4, motion="kinematic",
                              tasks=[{"x": x, "y": y, "inspections": k} for x, y, k in BOARD])
        return policies.rollout(e, alloc, seed=1)["completion_time"]
    assert ideal("dplan") == ideal("lookahead")


def test_every_robot_keeps_its_message_budget():
    alloc = policies.make_allocator("dplan")
    e = policies.make_env(alloc, num_robots=5, motion="kinematic", coordination="distributed",
                          tasks=[{"x": x, "y": y, "inspections": k} for x, y, k in BOARD])
    team = policies.as_distributed(alloc)
    policies.rollout(e, team, seed=0)
    assert max(team.peaks) <= min(team.budgets) and sum(team.held_back()) == 0
    assert all(r.work.units > 0 for r in team.robots)  # each robot planned by itself


def test_inspection_reports_are_true_and_repair_what_the_loss_took(monkeypatch):
    """Every INSPECTED a robot sends lists only inspections it made (the event log), and
    under loss its teammates' planning boards learn inspections their beliefs missed."""
    sent, repaired = [], []
    act = PlannerRobot.act

    def spy(self, view):
        out = act(self, view)
        sent.extend((self.index, view.time, set(p[0])) for k, p, _ in out.messages
                    if k is INSPECTED)
        belief = np.asarray(view.board.inspected, bool)  # the belief, before the reports
        repaired.append(any(not belief[s, j] for s, ts in self.told.items() for j in ts))
        return out

    monkeypatch.setattr(PlannerRobot, "act", spy)
    env, m = rollout("t12_w00", 5, radio={"loss": 0.4}, max_time=400.0)
    done = {}
    for e in env.world.events:
        if e.kind == "inspection":
            done.setdefault(e.robot, []).append((e.time, e.task))
    assert sent and m["all_tasks_complete"]
    for robot, time, tasks in sent:
        assert tasks <= {j for t, j in done.get(robot, []) if t <= time + 1e-9}
    assert any(repaired)
