"""Whole CBBA episodes on the shipped worlds in the kinematic model, in both modes: every
task completes (in the distributed mode with radio loss 0.2 and robot 1 failing at 30 s,
every task the failure leaves possible), never a masked action, never two slots of a task
in one robot's bundle, the same seed gives the same episode."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import mrta_env
import policies
from policies import DistributedTeam
from policies.cbba import CBBAAllocator
from policies.cbba.robot import cbba_robot

WORLDS = mrta_env.worlds.names()
MODES = ("ideal", "distributed")
FULL = [(w, m, mode) for w in WORLDS for m in (5, 10) for mode in MODES]
# a few of them in the default run, each tier and both team sizes in each mode; all 160 are
# `slow` (about 15 minutes on one core)
SUBSET = [(WORLDS[k], m, mode) for k, (m, mode) in
          ((3, (5, "ideal")), (17, (10, "ideal")), (25, (5, "distributed")),
           (38, (10, "distributed")))]


class CheckedAllocator(CBBAAllocator):
    """The ideal allocator, checking every decision: claims within the masks, one robot per
    task, and a conflict-free consensus (each item one winner, no robot two slots of a
    task)."""

    def decide(self, observations, infos):
        d = super().decide(observations, infos)
        claims = [a for a in d.actions.values() if a > 0]
        assert len(set(claims)) == len(claims), f"two robots claim one task: {d.actions}"
        for agent, action in d.actions.items():
            assert observations[agent]["action_mask"][action] == 1, (agent, action)
        if self.last is not None:
            for r, bundle in self.last.bundles.items():
                tasks = [it // bundle.slots for it in bundle.items]
                assert len(tasks) == len(set(tasks)), (r, bundle.items)
                assert all(self.last.z[it] == r for it in bundle.items)
        return d


class CheckedTeam(DistributedTeam):
    """The robots' protocols, checking every step: claims within each robot's mask, no
    robot with two slots of a task (its bundle and the item it holds)."""

    def decide(self, observations, infos):
        d = super().decide(observations, infos)
        for agent, action in d.actions.items():
            assert observations[agent]["action_mask"][action] == 1, (agent, action)
        for robot in self.robots:
            tasks = [it // robot.m for it in robot.bundle.items]
            if robot.holding >= 0:
                tasks.append(robot.holding // robot.m)
            assert len(tasks) == len(set(tasks)), (robot.index, robot.bundle.items)
            mine = np.flatnonzero(robot.z == robot.index).tolist()
            assert sorted(mine) == sorted(robot.bundle.items + [robot.holding] * (
                robot.holding >= 0)), (robot.index, mine, robot.bundle.items)
        return d


def episode(world, m, mode, seed=0):
    alloc = CheckedAllocator()
    kwargs = {}
    if mode == "distributed":
        kwargs = {"coordination": "distributed", "radio": {"loss": 0.2},
                  "faults": {"schedule": [(30.0, 1)]}}
    env = policies.make_env(alloc, num_robots=m, task_file=mrta_env.worlds.path(world),
                            motion="kinematic", **kwargs)
    runner = alloc
    if mode == "distributed":
        def factory(index, team, rng):
            return cbba_robot(alloc, index, team, rng)

        runner = CheckedTeam(factory, name="cbba")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        metrics = policies.rollout(env, runner, seed=seed)
    return env, runner, metrics


def check(env, metrics):
    assert not metrics["truncated"], metrics
    if not metrics["tasks_stranded"]:
        assert metrics["all_tasks_complete"], metrics
    pairs = [(agent, task) for _, agent, task in env.inspections]
    assert len(pairs) == len(set(pairs)), "a robot inspected a task twice"


@pytest.mark.parametrize(("world", "m", "mode"), SUBSET,
                         ids=[f"{w}-{m}-{mode}" for w, m, mode in SUBSET])
def test_every_task_completes(world, m, mode):
    env, _, metrics = episode(world, m, mode)
    check(env, metrics)


@pytest.mark.slow
@pytest.mark.parametrize(("world", "m", "mode"), FULL,
                         ids=[f"{w}-{m}-{mode}" for w, m, mode in FULL])
def test_every_task_completes_on_every_world(world, m, mode):
    env, _, metrics = episode(world, m, mode)
    check(env, metrics)


def test_the_failure_leaves_a_feasible_world_complete():
    """A world where robot 1's failure strands nothing: every task completes without it."""
    env, _, metrics = episode("t12_w04", 10, "distributed")
    assert metrics["tasks_stranded"] == 0 and metrics["all_tasks_complete"], metrics
    assert [f["robot"] for f in metrics["failure_events"]] == ["corobot_1"]


def test_the_same_seed_gives_the_same_episode_under_loss():
    runs = [episode("t06_w01", 5, "distributed", seed=3) for _ in range(2)]
    (env_a, _, a), (env_b, _, b) = runs
    assert a == b
    assert env_a.inspections == env_b.inspections
    _, _, other = episode("t06_w01", 5, "distributed", seed=4)
    assert other["messages_lost"] != a["messages_lost"]  # the loss is drawn from the seed


def test_the_ideal_mode_counts_its_messages():
    env, alloc, metrics = episode("t12_w00", 5, "ideal")
    assert alloc.last is not None and alloc.last.converged
    assert metrics["messages_sent"] > 0
    # every claim an ACCEPT, every inspection a PERFORMED, and some CBBA rounds besides
    assert metrics["messages_sent"] > metrics["inspections"] * 2
