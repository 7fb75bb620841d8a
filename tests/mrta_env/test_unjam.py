"""Jams in the physics model: retired robots that stay park clear of the tasks and make way,
a holder pinned at a wall turns the free way (``controller.bump_flip``), and the optional
progress watchdog (``inspection.give_up_after``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env.config import ArenaConfig, ConfigError
from mrta_env.sim.placement import sample_tasks
from mrta_env.sim.unjam import ProgressWatch, clear_spot


def test_clear_spot_is_the_nearest_candidate_clear_of_tasks_walls_and_robots():
    arena = ArenaConfig()
    tasks = np.array([[0.0, 0.0], [2.0, 0.0]])
    assert clear_spot(np.array([0.0, 5.0]), tasks, np.zeros((0, 2)), arena, 0.25, 1.5) is None
    spot = clear_spot(np.array([0.2, 0.0]), tasks, np.array([[0.0, -1.7]]), arena, 0.25, 1.5)
    assert spot is not None
    assert np.hypot(*(tasks - spot).T).min() >= 1.5
    assert np.hypot(*(spot - [0.0, -1.7])) >= 0.55
    # the nearest such point: no candidate ring inside it is clear
    assert np.hypot(*(spot - [0.2, 0.0])) <= 1.5 + 1e-9
    cornered = clear_spot(np.array([9.6, 9.6]), np.array([[9.0, 9.0]]), np.zeros((0, 2)),
                          arena, 0.25, 1.5)
    assert cornered is not None and (np.abs(cornered) <= 10.0 - 0.5).all()


def test_progress_watch_flags_a_holder_that_stopped_closing_in():
    watch = ProgressWatch(2, timeout=5.0)
    watch.start(0, 0.0)
    watch.start(1, 0.0)
    going = np.array([0, 1])
    assert watch.stuck(going, np.array([5.0, 5.0]), 1.0).tolist() == []
    assert watch.stuck(going, np.array([4.0, 4.95]), 4.0).tolist() == []  # 1 closes in
    assert watch.stuck(going, np.array([3.0, 4.95]), 6.5).tolist() == [1]


def _jammed_world(seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [{"x": t.x, "y": t.y, "inspections": t.inspections}
            for t in sample_tasks(rng, 6, (3.0, 3.0), 0.6, 1.2, (3, 5))]


@pytest.mark.parametrize("seed", [5, 13])
def test_twenty_robots_in_six_metres_with_retired_robots_staying_finish(seed):
    # before parked robots made way and parked clear of the tasks, these worlds (like 5 of
    # seeds 0-15) jammed until max_time: a holder trapped behind robots that had retired
    alloc = policies.make_allocator("hungarian")
    env = policies.make_env(alloc, num_robots=20, tasks=_jammed_world(seed),
                            arena={"width": 6.0, "height": 6.0}, retired_robots="stay",
                            max_time=400.0)
    metrics = policies.rollout(env, alloc, seed=seed)
    assert metrics["all_tasks_complete"] and not metrics["truncated"]
    assert metrics["completion_time"] < 120.0


def test_the_watchdog_gives_a_task_up_and_frees_the_robot():
    # the robot faces away from its task: turning on the spot makes no progress for 0.3 s
    env = mrta_env.parallel_env(num_robots=1, tasks=[{"x": 0.0, "y": 5.0, "inspections": 1}],
                                start_poses=[(0.0, 0.0, -math.pi / 2)],
                                inspection={"give_up_after": 0.3})
    env.reset(seed=0)
    obs, _, _, _, infos = env.step({"corobot_0": 1})
    world = env.world
    kinds = [e.kind for e in world.events]
    assert "give_up" in kinds and infos["corobot_0"]["status"] == "free"
    assert world.board.assigned[0] == -1 and obs["corobot_0"]["action_mask"][1] == 1
    assert env.metrics()["tasks_given_up"] == 1
    assert env.metrics()["robots"][0]["given_up"] == 1


def test_without_the_watchdog_nobody_gives_up():
    env = mrta_env.parallel_env(num_robots=1, tasks=[{"x": 0.0, "y": 5.0, "inspections": 1}],
                                start_poses=[(0.0, 0.0, -math.pi / 2)])
    metrics = policies.rollout(env, policies.make_allocator("greedy",), seed=0)
    assert metrics["tasks_given_up"] == 0 and metrics["all_tasks_complete"]


@pytest.mark.parametrize("key", ["give_up_after", "park_clearance"])
def test_negative_settings_are_refused_by_name(key):
    with pytest.raises(ConfigError, match=f"inspection.{key}"):
        mrta_env.parallel_env(num_robots=5, inspection={key: -1.0})


def _pinned_holder(flip: bool) -> float:
    """A holder with its front-left corner at the north wall, a free teammate right behind
    it (so it may not reverse), its task to its right: seconds until it inspects (or the
    40 s cut-off, ``max_time``: no decision falls due while it stands, so one step runs to
    the end). From a 15-robot auction episode that stood still from 96 s to max_time."""
    env = mrta_env.parallel_env(num_robots=2, tasks=[{"x": 6.23, "y": 8.98, "inspections": 2}],
                                start_poses=[(4.97, 9.75, 1.2132), (5.40, 9.37, 3.09)],
                                auto_retire=False, controller={"bump_flip": flip},
                                max_time=40.0)
    env.reset(seed=0)
    env.step({"corobot_0": 1, "corobot_1": 0})
    while env.world.time < 40.0 and not env.inspections:
        env.step({a: 0 for a in env.agents})
    return env.world.time


def test_a_holder_pinned_at_a_wall_turns_the_free_way():
    assert _pinned_holder(True) < 20.0


def test_the_pinned_holder_stands_still_with_the_bumper_rule_before():
    assert _pinned_holder(False) >= 40.0
