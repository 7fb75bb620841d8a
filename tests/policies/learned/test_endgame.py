"""The learned allocator's endgame rule (``retire_idle``): which robots the chain left
waiting, which of them the team can spare, and episodes with it that still complete."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env import Status
from mrta_env.sim.placement import sample_tasks
from policies.learned import LearnedAllocator
from policies.learned.allocator import chain_claims
from policies.learned.endgame import queued_rows, spare_robots

from .helpers import random_net

NO = -np.inf


def test_queued_rows_tell_a_queue_action_from_waiting_and_from_losing_everything():
    # actions: 0 wait, 1..3 tasks 0..2; task 2 (action 3) is a queue action (held) for all
    logp = np.log(np.array([
        [0.2, 0.7, 0.05, 0.05],  # robot 0: task 0 first, loses it to robot 1, then waits
        [0.1, 0.9, 0.0, 0.0],    # robot 1: task 0 (surer), claims it
        [0.1, 0.3, 0.05, 0.55],  # robot 2: its queue action first: it waits, queued
        [0.3, 0.1, 0.6, 0.0],    # robot 3: task 1, claims it
        [0.1, 0.5, 0.0, 0.4],    # robot 4: task 0 (taken), then its queue action: queued
    ]) + 1e-300)
    stop = np.zeros_like(logp, dtype=bool)
    stop[:, 3] = True
    choice, _ = chain_claims(logp, stop)
    assert choice.tolist() == [0, 1, 0, 2, 0]
    assert queued_rows(logp, choice, stop).tolist() == [False, False, True, False, True]
    assert not queued_rows(logp, choice).any()  # no queue actions: nobody queued
    # waiting not allowed (-inf) and every task taken by a surer robot: not queued either
    lone = np.array([[NO, np.log(0.5), NO, NO], [NO, np.log(0.9), NO, NO]])
    choice, _ = chain_claims(lone, np.zeros_like(lone, dtype=bool))
    assert choice.tolist() == [0, 1]
    assert queued_rows(lone, choice, np.zeros_like(lone, dtype=bool)).tolist() == [False, False]


def test_equal_log_probabilities_go_to_the_nearer_robot():
    # each robot's only valid action is task 0: log-probability 0 for both
    logp = np.array([[NO, 0.0], [NO, 0.0]])
    assert chain_claims(logp)[0].tolist() == [1, 0]  # without distances: the lower row
    assert chain_claims(logp, near=np.array([[9.0], [2.0]]))[0].tolist() == [0, 1]
    # a surer robot still wins, however far
    sure = np.array([[np.log(0.2), np.log(0.8)], [NO, 0.0]])
    assert chain_claims(sure, near=np.array([[1.0], [5.0]]))[0].tolist() == [0, 1]


def board(kit, xy, task_xy, remaining, status=None, task=None, assigned=None, inspected=None):
    obs, infos, team = kit.board_point(xy, task_xy, remaining, status=status, task=task,
                                       assigned=assigned, inspected=inspected)
    return infos[team.agents[0]]["board"]


def test_spare_robots_go_farthest_first_up_to_the_work_nobody_holds(kit):
    xy = [(0, 0), (1, 0), (8, 0), (-9, 0)]
    b = board(kit, xy, [(0, 1)], [1])
    # robot 0 claims the one task: nothing is left unheld, but the task keeps its two
    # nearest robots (0 and 1: the one it needs and one in reserve)
    claim = np.array([0, -1, -1, -1])
    assert spare_robots(b, np.array([1, 2, 3]), claim).tolist() == [3, 2]
    assert spare_robots(b, np.array([0, 1, 2, 3]), np.full(4, -1)).tolist() == [3, 2]
    assert spare_robots(b, np.array([2, 0]), np.full(4, -1)).tolist() == [2]
    # no work left at all: every candidate may go (all equally far from it: in their order)
    done = board(kit, xy, [(0, 1)], [0])
    assert spare_robots(done, np.array([1, 3, 2]), np.full(4, -1)).tolist() == [1, 3, 2]


def test_spare_robots_keep_each_tasks_nearest_two(kit):
    # two tasks of one inspection each: robots 0, 1 are task 0's nearest two, 2, 3 task 1's;
    # robots 4 and 5 are far from both and go, the farther (5) first
    xy = [(-9, 0), (-8, 0), (9, 0), (8, 0), (0, 9), (0, -9)]
    b = board(kit, xy, [(-9, 1), (9, 1)], [1, 1])
    assert spare_robots(b, np.arange(6), np.full(6, -1)).tolist() == [5, 4]
    # claims of both tasks leave nothing open: the same two go (the others are reserves)
    assert spare_robots(b, np.arange(6), np.array([0, -1, 1, -1, -1, -1])).tolist() == [5, 4]
    assert spare_robots(b, np.array([], dtype=np.int64), np.full(6, -1)).tolist() == []


def test_spare_robots_leave_enough_robots_for_every_task(kit):
    # task 0 needs 3 more inspections, robot 0 holds it, robot 3 inspected it: robots 0, 1
    # and 2 are exactly the three that can, so neither 1 nor 2 may go (though one free robot
    # is surplus: 3 free, 2 inspections open); robot 3 may
    xy = [(0, 0), (1, 0), (2, 0), (3, 0)]
    status = [Status.ASSIGNED, Status.FREE, Status.FREE, Status.FREE]
    inspected = np.zeros((4, 1), bool)
    inspected[3, 0] = True
    b = board(kit, xy, [(0, 1)], [3], status=status, task=[0, -1, -1, -1],
              assigned=[0], inspected=inspected)
    assert spare_robots(b, np.array([1, 2]), np.full(4, -1)).tolist() == []
    assert spare_robots(b, np.array([1, 2, 3]), np.full(4, -1)).tolist() == [3]


def _episode(alloc, robots, seed, motion="kinematic", **world):
    """Metrics and, per retirement the allocator asked for, whether that robot could still
    have inspected something then (not useless)."""
    early = []

    class Watch:
        def reset(self, team, seed=None):
            alloc.reset(team, seed)
            self.agents = team.agents

        def reset_options(self):
            return alloc.reset_options()

        def decide(self, observations, infos):
            decision = alloc.decide(observations, infos)
            b = next(iter(infos.values()))["board"]
            for agent in decision.retire:
                r = self.agents.index(agent)
                assert b.status[r] == Status.FREE and not b.more_arrivals
                early.append(bool((b.on_board & ~b.inspected[r] & (b.remaining > 0)).any()))
            return decision

    env = policies.make_env(alloc, num_robots=robots, motion=motion, **world)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        met = policies.rollout(env, Watch(), seed=seed)
    return met, early


def test_episodes_with_the_rule_complete_and_retire_robots_that_could_still_work():
    early_somewhere = False
    for seed in range(5):
        tasks = sample_tasks(np.random.default_rng(seed), 6 + 3 * seed, inspections_range=(1, 4))
        on, early = _episode(LearnedAllocator(model=random_net(seed, actions="queue")), 9,
                             seed, tasks=tasks)
        assert on["all_tasks_complete"] and not on["truncated"], seed
        off, late = _episode(LearnedAllocator(model=random_net(seed, actions="queue"),
                                              retire_idle=False), 9, seed, tasks=tasks)
        assert off["all_tasks_complete"] and not any(late), seed  # only useless ones retire
        early_somewhere |= any(early)
    assert early_somewhere  # the rule retired a robot that could still have inspected


def test_the_shipped_model_retires_spare_robots_in_physics():
    world = mrta_env.worlds.path("t12_w00")
    for motion in ("kinematic", "physics"):
        on, early = _episode(policies.make_allocator("learned"), 20, 0, motion, task_file=world)
        assert on["all_tasks_complete"] and any(early), motion
    again, _ = _episode(policies.make_allocator("learned"), 20, 0, "physics", task_file=world)
    assert again["completion_time"] == on["completion_time"]


def test_not_with_confidence_rules_nor_while_tasks_will_arrive(kit):
    # robot 3 holds task 1 (so waiting is allowed); robots 0-2 are free near task 0 and,
    # with wait_bias -50, each robot's most likely action is waiting by far
    alloc = LearnedAllocator(model=random_net(1, actions="queue"), wait_bias=-50.0)
    status = [Status.FREE] * 3 + [Status.ASSIGNED]
    obs, infos, team = kit.board_point([(0, 0), (5, 5), (-5, -5), (9, 9)], [(1, 1), (9, 8)],
                                       [1, 1], status=status, task=[-1, -1, -1, 1],
                                       assigned=[-1, 3])
    alloc.reset(team, seed=0)
    # robots 0 and 1 are the two nearest to task 0, robots 3 and 1 to task 1: robot 2 goes
    assert alloc.decide(obs, infos).retire == ("corobot_2",)
    for change in ({"more_arrivals": True}, {"gain": np.ones((4, 2))}):
        b = replace(infos[team.agents[0]]["board"], **change)
        alloc.reset(team, seed=0)
        assert alloc.decide(obs, {a: {"board": b} for a in team.agents}).retire == ()
    off = LearnedAllocator(model=random_net(1, actions="queue"), wait_bias=-50.0,
                           retire_idle=False)
    off.reset(team, seed=0)
    assert off.decide(obs, infos).retire == ()
    assert "retire_idle=False" in repr(off) and "retire_idle" not in repr(alloc)


def test_bad_retire_idle():
    for bad in ("yes", 1, 0.5):
        with pytest.raises(ValueError, match="retire_idle must be True or False"):
            LearnedAllocator(model=random_net(), retire_idle=bad)
    with pytest.raises(ValueError, match="retire_idle is a version 2 option"):
        LearnedAllocator(path="x.zip", retire_idle=True)
    with pytest.raises(ValueError, match="retire_idle"):
        policies.make_allocator("learned[retire_idle=maybe]")


def test_distributed_bids_break_equal_log_probabilities_by_distance(kit):
    from policies.common.protocol import RobotView
    from policies.learned import learned_robot

    # one task, no teammate holding anything, no more arrivals: waiting is not allowed, so
    # each robot's only valid action is the task (log-probability 0 for both)
    obs, infos, team = kit.board_point([[0, 0], [6, 0]], [[5, 0]])
    alloc = LearnedAllocator(model=random_net(6, actions="queue"))
    board = infos["corobot_0"]["board"]
    bids = []
    for i in (0, 1):
        robot = learned_robot(alloc, i, team, np.random.default_rng(0))
        view = RobotView(agent=f"corobot_{i}", index=i, time=1.0, mask=np.ones(1, bool),
                         board=board, inbox=(), timer=False, bid_window=0.5)
        assert robot.log_probs(view)[1] == 0.0
        bids.append(float(robot.values(view)[0]))
    assert bids[1] > bids[0] > -1e-4  # the nearer robot (1 m against 5 m) bids higher
    assert np.float32(bids[1]) > np.float32(bids[0])  # and still does on the wire


@pytest.mark.parametrize("seed", range(40))
def test_spare_robots_keep_their_promises_on_random_boards(kit, seed):
    rng = np.random.default_rng(seed)
    m, n = int(rng.integers(1, 12)), int(rng.integers(1, 8))
    xy, txy = rng.uniform(-9, 9, (m, 2)), rng.uniform(-9, 9, (n, 2))
    remaining = rng.integers(0, 4, n)
    status = rng.choice([Status.FREE, Status.FREE, Status.ASSIGNED, Status.RETIRED], m)
    inspected = rng.random((m, n)) < 0.3
    task = np.full(m, -1)
    assigned = np.full(n, -1)
    for r in np.flatnonzero(status == Status.ASSIGNED):  # each busy robot holds an open task
        open_ = np.flatnonzero((remaining > 0) & (assigned < 0) & ~inspected[r])
        if len(open_):
            task[r] = assigned[open_[0]] = open_[0]
        else:
            status[r] = Status.FREE
    b = board(kit, xy, txy, remaining, status=status, task=task, assigned=assigned,
              inspected=inspected)
    free = np.flatnonzero(status == Status.FREE)
    claims = np.full(m, -1)
    for r in free[: len(free) // 3]:  # a few claims of this decision
        open_ = np.flatnonzero((remaining > 0) & (assigned < 0) & ~inspected[r]
                               & ~np.isin(np.arange(n), claims))
        if len(open_):
            claims[r] = open_[0]
    candidates = np.array([r for r in free if claims[r] < 0], dtype=np.int64)
    out = spare_robots(b, candidates, claims)
    assert set(out.tolist()) <= set(candidates.tolist()) and len(set(out.tolist())) == len(out)
    stay = (status <= Status.INSPECTING) & ~np.isin(np.arange(m), out)
    left = np.where(b.on_board, b.remaining, 0)
    # every task keeps enough robots that have not inspected it (a board already short of
    # robots for some task retires nobody)
    before = ((status <= Status.INSPECTING)[:, None] & ~inspected).sum(axis=0)
    if np.any(before < left):
        assert len(out) == 0
    assert np.all((stay[:, None] & ~inspected).sum(axis=0) >= np.minimum(left, before))
    # the free robots that stay are at least the inspections nobody holds or claims
    held = (assigned >= 0) | np.isin(np.arange(n), claims[claims >= 0])
    unheld = left.sum() - np.count_nonzero(held & (left > 0))
    if len(out):
        assert np.count_nonzero(status == Status.FREE) - np.count_nonzero(claims >= 0) \
            - len(out) >= unheld
    # nobody that is among a task's k + 1 nearest robots that can still inspect it
    gap = np.linalg.norm(xy[:, None, :] - txy[None, :, :], axis=2)
    for r in out.tolist():
        for j in np.flatnonzero(left > 0):
            able = np.flatnonzero((status <= Status.INSPECTING) & ~inspected[:, j])
            nearest = able[np.argsort(gap[able, j], kind="stable")][: left[j] + 1]
            assert r not in nearest, (r, j)


def test_distributed_robots_retire_only_when_useless():
    # the rule is the ideal mode's: over the radio a robot that could still inspect stays
    world = mrta_env.worlds.path("t12_w00")
    alloc = policies.make_allocator("learned")
    env = policies.make_env(alloc, num_robots=20, task_file=world, motion="kinematic",
                            coordination="distributed", radio={"loss": 0.2, "latency": 0.1})
    retired_early = []
    obs, infos = env.reset(seed=0, options=alloc.reset_options())
    team = policies.as_distributed(alloc)
    team.reset(policies.TeamSpec.from_env(env), seed=0)
    while env.agents:
        decision = team.decide(obs, infos)
        truth = env.world.board_view()
        for agent in decision.retire:
            r = env.possible_agents.index(agent)
            retired_early.append(bool((truth.on_board & ~truth.inspected[r]
                                       & (truth.remaining > 0)).any()))
        obs, _, _, _, infos = policies.apply_decision(env, decision)
    assert env.metrics()["all_tasks_complete"] and not any(retired_early)
