"""Allocators in worlds beyond the thesis's (issue 34): each declares the scenario features it
handles and is refused by name elsewhere; the thesis allocators plan with the objective's cost
(priority-weighted distances) and skip tasks they cannot reach before the deadline."""

from __future__ import annotations

import numpy as np
import pytest

import policies
from mrta_env.config import TaskSpec
from policies.spatial_queue.allocator import task_scores, weighted_task_scores
from policies.spec import AllocatorSpec, Style

HANDLING = ("greedy", "auction", "hungarian", "hungarian_online", "spatial_queue", "lookahead",
            "random")


def _metrics(name: str, seed: int = 0, **config) -> dict:
    alloc = policies.make_allocator(name)
    env = policies.make_env(alloc, **config)
    return policies.rollout(env, alloc, seed=seed)


def _world(n: int = 10, seed: int = 3, deadlines: bool = True) -> tuple[TaskSpec, ...]:
    rng = np.random.default_rng(seed)
    return tuple(TaskSpec(round(float(x), 2), round(float(y), 2), int(k),
                          deadline=float(d) if deadlines else None, priority=float(p))
                 for x, y, k, d, p in zip(rng.uniform(-8, 8, n), rng.uniform(-8, 8, n),
                                          rng.integers(1, 3, n), rng.uniform(15, 90, n),
                                          rng.choice([1.0, 4.0], n)))


def test_an_allocator_that_does_not_declare_a_feature_is_refused_by_name():
    alloc = policies.make_allocator("cbba")
    env = policies.make_env(alloc, num_robots=3, tasks=_world(4), motion="kinematic")
    with pytest.raises(policies.UnsupportedScenarioError, match=r"cbba.*'deadlines'"):
        policies.rollout(env, alloc, seed=0)
    # the learned allocator (its model takes seconds to load) is refused the same way: it
    # declares no feature (its observation carries no priorities or deadlines)
    assert policies.spec("learned").handles == frozenset()
    assert policies.spec("lookahead").handles == frozenset({"priorities", "deadlines",
                                                            "speeds"})


def test_an_unregistered_allocator_without_handles_is_refused():
    class Nearest(policies.SnapshotAllocator):
        name = "nearest_example"

        def _decide(self, snap):
            return snap.decision(snap.greedy.assignment)

    alloc = Nearest()
    env = policies.make_env(alloc, num_robots=2, tasks=_world(3, deadlines=False),
                            motion="kinematic", objective="weighted_completion")
    with pytest.raises(policies.UnsupportedScenarioError, match="nearest_example.*priorities"):
        policies.rollout(env, alloc, seed=0)
    alloc.handles = frozenset({"priorities"})
    assert policies.rollout(env, alloc, seed=0)["end_reason"] == "complete"


def test_a_spec_naming_an_unknown_feature_is_refused():
    with pytest.raises(ValueError, match="unknown scenario feature"):
        AllocatorSpec(name="x", kind="example", summary="x", build=object,
                      style=Style("X", "x", "#000000", "o"), handles=frozenset({"weather"}))


@pytest.mark.parametrize("name", ["greedy", "auction", "hungarian_online", "spatial_queue",
                                  "hungarian", "lookahead"])
def test_a_priority_aware_allocator_goes_to_the_heavier_task_first(name):
    # task 0 is 2 m away with priority 1, task 1 is 3 m away with priority 5: under the
    # weighted completion time the robot should take task 1 first (3 / 5 ** 0.5 < 2 / 1)
    tasks = (TaskSpec(-2.0, 0.0, 1), TaskSpec(3.0, 0.0, 1, priority=5.0))
    firsts = {}
    for aware in (True, False):
        alloc = policies.make_allocator(name, priority_aware=aware)
        env = policies.make_env(alloc, num_robots=1, tasks=tasks, motion="kinematic",
                                start_poses=[(0.0, 0.0, 0.0)],
                                objective="weighted_completion")
        policies.rollout(env, alloc, seed=0)
        firsts[aware] = next(e.task for e in env.world.events if e.kind == "claim")
    assert firsts == {True: 1, False: 0}


def test_the_weighted_spatial_queue_is_the_thesis_s_with_equal_priorities():
    rng = np.random.default_rng(0)
    robots, tasks = rng.uniform(-5, 5, (4, 2)), rng.uniform(-5, 5, (7, 2))
    own = rng.random((4, 7)) < 0.7
    for in_matrix in (None, own):
        scores, _ = weighted_task_scores(robots, tasks, np.ones(7), in_matrix)
        assert np.allclose(scores, task_scores(robots, tasks, in_matrix))
    # a heavier task draws the look-ahead toward itself and scores higher
    w = np.ones(7)
    w[3] = 5.0
    heavy, _ = weighted_task_scores(robots, tasks, w)
    assert (heavy[:, 3] > task_scores(robots, tasks)[:, 3]).all()


def test_a_task_that_cannot_be_reached_before_its_deadline_is_not_claimed():
    # 9 m at 0.5 m/s takes 18 s: the deadline of 15 s cannot be met; the farther one can
    tasks = (TaskSpec(9.0, 0.0, 1, deadline=15.0), TaskSpec(-9.5, 0.0, 1, deadline=60.0))
    for name in HANDLING[:-1]:
        alloc = policies.make_allocator(name)
        env = policies.make_env(alloc, num_robots=1, tasks=tasks, motion="kinematic",
                                start_poses=[(0.0, 0.0, 0.0)])
        m = policies.rollout(env, alloc, seed=0)
        claims = [e.task for e in env.world.events if e.kind == "claim"]
        assert claims == [1], name
        assert m["end_reason"] == "expired" and m["tasks_missed"] == 1


@pytest.mark.parametrize("name, motion", [(n, "kinematic") for n in HANDLING]
                         + [("greedy", "physics"), ("hungarian", "physics")]
                         + [pytest.param(n, "physics", marks=pytest.mark.slow)
                            for n in HANDLING if n not in ("greedy", "hungarian")])
def test_every_handling_allocator_ends_a_deadline_world_deterministically(name, motion):
    config = dict(num_robots=3, tasks=_world(6), motion=motion, objective="missed_weighted",
                  max_time=300.0)
    first = _metrics(name, seed=1, **config)
    assert first["end_reason"] in ("complete", "expired")
    assert first == _metrics(name, seed=1, **config)


def test_priority_aware_allocators_lower_the_weighted_completion_time():
    # ten worlds of 12 tasks with priorities 1 or 4, no deadlines, 4 robots: the sum over the
    # worlds of the weighted completion time is lower with the objective's cost (the spatial
    # queue's weighted matrix is not asserted: it wins on some world sets and loses on others
    # by a few per cent, see the scenario report)
    for name in ("greedy", "auction", "hungarian_online"):
        totals = {}
        for aware in (True, False):
            variant = name if aware else f"{name}[priority_aware=False]"
            totals[aware] = sum(
                _metrics(variant, num_robots=4, tasks=_world(12, seed=s, deadlines=False),
                         motion="kinematic", objective="weighted_completion")
                ["weighted_completion_time"] for s in range(10))
        assert totals[True] < totals[False], (name, totals)


@pytest.mark.parametrize("seed", range(4))
def test_no_inspection_begins_at_or_after_a_deadline_by_the_event_log(seed):
    # dwell 1.5 s, so that inspections under way at a deadline happen too
    tasks = _world(8, seed=seed)
    for name in ("greedy[priority_aware=False]", "spatial_queue", "random"):
        alloc = policies.make_allocator(name)
        env = policies.make_env(alloc, num_robots=3, tasks=tasks, motion="kinematic",
                                inspection={"dwell_time": 1.5}, objective="missed_weighted")
        policies.rollout(env, alloc, seed=seed)
        w = env.world
        deadline = {j: t.deadline for j, t in enumerate(tasks)}
        for begin, end, _, task in w.inspection_spans:
            assert begin < end < deadline[task]  # one under way at the deadline is lost
        expired = {e.task: e.time for e in w.events if e.kind == "expiry"}
        for begin, _, _, task in w.inspection_spans:
            assert task not in expired or begin < expired[task]
        for task, t in expired.items():
            assert t == pytest.approx(deadline[task])
            assert not w.board.complete[task]
