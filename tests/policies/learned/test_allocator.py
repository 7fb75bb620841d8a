"""The learned allocator (version 2): episodes in both coordination modes at team and task
counts it never trained on, within its masks, the same for the same seed; the claim chain;
the shipped model; version 1 kept."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env.sim.placement import sample_tasks
from policies.learned import (
    DEFAULT_WEIGHTS,
    LearnedAllocator,
    LearnedRobot,
    chain_claims,
    learned_robot,
)

from .helpers import random_net


class Checked:
    """Wraps an allocator (or a distributed team); every claim must be in its robot's mask;
    records the claims."""

    def __init__(self, inner):
        self.inner, self.log = inner, []

    def reset(self, team, seed=None):
        self.inner.reset(team, seed)

    def decide(self, observations, infos):
        decision = self.inner.decide(observations, infos)
        for agent, action in decision.actions.items():
            assert observations[agent]["action_mask"][action] == 1, (agent, action)
        self.log.append(sorted(decision.actions.items()))
        return decision


class CheckedTeam(policies.DistributedTeam):
    """A distributed team whose every claim must be in its robot's mask (by its belief)."""

    def __init__(self, team):
        super().__init__(team.factory, team.name)
        self.log = []

    def decide(self, observations, infos):
        decision = super().decide(observations, infos)
        for agent, action in decision.actions.items():
            assert observations[agent]["action_mask"][action] == 1, (agent, action)
        self.log.append(sorted(decision.actions.items()))
        return decision


def run(alloc, robots, tasks, seed=0, **env):
    env.setdefault("motion", "kinematic")
    e = policies.make_env(alloc, num_robots=robots, tasks=tasks, **env)
    rec = CheckedTeam(policies.as_distributed(alloc)) \
        if env.get("coordination") == "distributed" else Checked(alloc)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        met = policies.rollout(e, rec, seed=seed)
    return met, rec.log


def tasks_of(n, seed=0, most=5):
    return sample_tasks(np.random.default_rng(seed), n, inspections_range=(1, most))


@pytest.mark.parametrize("robots,n", [(1, 3), (3, 30), (27, 9), (40, 55)])
def test_counts_never_seen_in_training_finish_within_the_masks(robots, n):
    met, log = run(LearnedAllocator(model=random_net(1)), robots, tasks_of(n, most=robots))
    assert met["all_tasks_complete"] and not met["truncated"]
    assert sum(map(len, log)) >= 1


def test_physics_too():
    met, _ = run(LearnedAllocator(model=random_net(2)), 4, tasks_of(5, most=3),
                 motion="physics")
    assert met["all_tasks_complete"]


def test_same_seed_same_episode_in_both_modes():
    for env in ({}, {"coordination": "distributed", "radio": {"loss": 0.3}}):
        a = run(LearnedAllocator(model=random_net(3)), 6, tasks_of(8, 4), seed=7, **env)
        b = run(LearnedAllocator(model=random_net(3)), 6, tasks_of(8, 4), seed=7, **env)
        assert a[1] == b[1] and a[0]["completion_time"] == b[0]["completion_time"]


def test_sampling_follows_the_seed_and_stays_within_the_masks():
    def go(seed):
        return run(LearnedAllocator(model=random_net(4), deterministic=False), 5,
                   tasks_of(7, 2), seed=seed)[1]

    assert go(3) == go(3)
    assert go(3) != go(4)


def test_distributed_lost_messages_and_a_failure_still_finish():
    alloc = LearnedAllocator(model=random_net(5))
    met, _ = run(alloc, 8, tasks_of(10, 6, most=4), coordination="distributed",
                 radio={"loss": 0.5}, faults={"schedule": [(20.0, 1)]})
    assert met["all_tasks_complete"]
    assert met["messages_sent"] > 0


def test_each_robot_bids_from_its_own_belief(kit):
    obs, infos, team = kit.board_point([[0, 0], [6, 0]], [[1, 0], [5, 0], [-4, 4]])
    net = random_net(6)
    robot = learned_robot(LearnedAllocator(model=net), 0, team, np.random.default_rng(0))
    assert isinstance(robot, LearnedRobot)
    from policies.common.protocol import RobotView

    board = infos["corobot_0"]["board"]
    view = RobotView(agent="corobot_0", index=0, time=1.0, mask=np.ones(3, bool), board=board,
                     inbox=(), timer=False, bid_window=0.5)
    act = robot.act(view)
    lp = robot.log_probs(view)
    assert np.isclose(np.exp(lp).sum(), 1.0)
    if lp.argmax() > 0:  # it bids its most likely task with that log-probability
        (kind, payload, _), = act.messages
        assert kind.name == "BID" and payload[0] == lp.argmax() - 1
        assert np.isclose(payload[1], lp.max())


def test_version_1_has_no_distributed_protocol():
    pytest.importorskip("sb3_contrib")
    v1 = policies.make_allocator("learned[version=1]")
    with pytest.raises(TypeError, match="version=1"):
        learned_robot(v1, 0, policies.TeamSpec(("a",), 1), np.random.default_rng(0))


def test_the_chain_gives_a_contested_task_to_the_surest_robot():
    logp = np.log(np.array([[0.1, 0.6, 0.3], [0.05, 0.7, 0.25], [0.5, 0.5, 1e-300]]))
    logp[2, 2] = -np.inf  # robot 2 may not claim task 1
    act, bids = chain_claims(logp)
    assert act.tolist() == [2, 1, 0]  # robot 1 is surer of task 0; robot 0 takes task 1
    assert bids.tolist() == [2, 1, 0]
    act, _ = chain_claims(np.array([[-np.inf, 0.0], [-np.inf, 0.0]]))
    assert act.tolist() == [1, 0]  # ties to the lower row; the other has nothing left


def chain_by_passes(logp):
    """The claim chain as the first version wrote it (task by task, pass after pass, until no
    two robots propose one task): the reference the deferred acceptance must agree with."""
    pref = np.array(logp, dtype=float)
    choice = pref.argmax(axis=1) if pref.shape[1] else np.zeros(len(pref), dtype=np.int64)
    bids = (choice > 0).astype(np.int64)
    changed = True
    while changed:
        changed = False
        for t in np.unique(choice[choice > 0]):
            rivals = np.flatnonzero(choice == t)
            if len(rivals) < 2:
                continue
            best = rivals[np.argmax(pref[rivals, t])]
            for loser in rivals[rivals != best]:
                pref[loser, t] = -np.inf
                nxt = int(pref[loser].argmax())
                choice[loser] = nxt if np.isfinite(pref[loser, nxt]) else 0
                bids[loser] += int(choice[loser] > 0)
                changed = True
    return choice, bids


@pytest.mark.parametrize("seed", range(4))
def test_the_chain_agrees_with_pass_by_pass_claims_and_keeps_the_rules(seed):
    rng = np.random.default_rng(seed)
    for _ in range(300):
        r, n = int(rng.integers(0, 9)), int(rng.integers(0, 7))
        if rng.random() < 0.4:  # coarse values: many ties within a row and across robots
            logp = rng.integers(-3, 1, size=(r, n + 1)).astype(float)
        else:
            logp = np.log(rng.dirichlet(np.ones(n + 1), size=r)) if r else np.zeros((0, n + 1))
        logp[rng.random(logp.shape) < 0.3] = -np.inf
        act, bids = chain_claims(logp)
        ref_act, ref_bids = chain_by_passes(logp)
        assert act.tolist() == ref_act.tolist() and bids.tolist() == ref_bids.tolist(), logp
        again = chain_claims(logp.copy())
        assert act.tolist() == again[0].tolist() and bids.tolist() == again[1].tolist()
        claimed = act[act > 0]
        assert len(claimed) == len(set(claimed.tolist()))  # no two robots on one task
        for i, a in enumerate(act):  # never a masked task (waiting when nothing is left)
            assert a == 0 or np.isfinite(logp[i, a]), (logp, act)
        assert (bids >= (act > 0)).all() and (bids <= n).all()


def test_bad_options():
    with pytest.raises(ValueError, match="version"):
        LearnedAllocator(model=random_net(), version=3)
    with pytest.raises(TypeError, match="SetNet"):
        LearnedAllocator(model=object())
    with pytest.raises(FileNotFoundError):
        LearnedAllocator(path="no/such/file.safetensors")


def test_the_wait_bias_option_and_the_team_size_bias_in_both_modes():
    for bad in (float("nan"), "2", True):
        with pytest.raises(ValueError, match="wait_bias must be a finite number"):
            LearnedAllocator(model=random_net(), wait_bias=bad)
    with pytest.raises(ValueError, match="version 2 option"):
        LearnedAllocator(path="x.zip", wait_bias=1.0)
    shipped = policies.make_allocator("learned")
    # the thesis's team sizes keep the bias the recipe calibrated; large teams get the
    # schedule's (train.wait_bias), and the distributed robots decode with the same one
    for m in (5, 20, 100):
        team = policies.TeamSpec(agents=tuple(f"corobot_{i}" for i in range(m)), max_tasks=4)
        shipped.reset(team, seed=0)
        assert shipped.bias == shipped.net.bias_for(m)
        assert learned_robot(shipped, 0, team, np.random.default_rng(0)).wait_bias \
            == shipped.bias
    assert shipped.net.bias_for(20) == shipped.net.wait_bias
    points = dict(shipped.net.wait_bias_by_team)  # the calibrated schedule ships with it
    assert points[20] == shipped.net.wait_bias and shipped.net.bias_for(100) == points[100]
    fixed = policies.make_allocator("learned[wait_bias=3]")
    fixed.reset(team, seed=0)
    assert fixed.bias == 3.0
    assert learned_robot(fixed, 1, team, np.random.default_rng(0)).wait_bias == 3.0


def test_the_shipped_model_loads_without_trust_and_describes_itself():
    alloc = policies.make_allocator("learned")
    assert alloc.path == DEFAULT_WEIGHTS and alloc.net is not None
    assert DEFAULT_WEIGHTS.stat().st_size < 3_000_000
    meta = json.loads(DEFAULT_WEIGHTS.with_suffix(".json").read_text())
    for key in ("command", "wall_s", "git_commit", "sha256", "timing", "best_stage"):
        assert key in meta, key
    assert meta["command"].startswith("mrta train")
    env = policies.make_env(alloc, num_robots=10, task_file=mrta_env.worlds.path("t12_w00"),
                            motion="kinematic")
    assert policies.rollout(env, Checked(alloc), seed=0)["all_tasks_complete"]
