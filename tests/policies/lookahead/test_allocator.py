"""The look-ahead allocator: valid, deterministic, checked options, and a planning model that
is the kinematic env's."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env import Status
from policies import as_distributed
from policies.common.snapshot import snapshot
from policies.lookahead import LookaheadAllocator
from policies.lookahead.allocator import crosses, uncrossed
from policies.lookahead.plan import execute, greedy_completion, plan_state
from policies.rollout import with_boards

from .boards import checked_episode


def _env(allocator, robots=5, world="t06_w00", motion="kinematic", **config):
    return policies.make_env(allocator, num_robots=robots,
                             task_file=str(mrta_env.worlds.path(world)), motion=motion,
                             **config)


def _episode(allocator, robots=5, world="t06_w00", seed=3, **config):
    """Run an episode by hand, checking every decision against the masks; returns the
    metrics and every decision."""
    return checked_episode(_env(allocator, robots, world, **config), allocator, seed)


def test_never_masked_and_beats_greedy_in_the_kinematic_model():
    metrics, decisions = _episode(LookaheadAllocator(plan_iterations=500, iterations=50))
    greedy = policies.make_allocator("greedy")
    base = policies.rollout(_env(greedy), greedy, seed=3)
    assert metrics["all_tasks_complete"] and metrics["tasks_completed"] == 6
    assert metrics["completion_time"] < 0.9 * base["completion_time"]
    kinds = {m.kind.name for d in decisions for m in d.messages}
    assert kinds == {"ACCEPT", "PERFORMED"}


def test_same_seed_same_episode_bit_for_bit():
    a = _episode(LookaheadAllocator(plan_iterations=300, iterations=30), robots=10,
                 world="t12_w01", seed=7)
    b = _episode(LookaheadAllocator(plan_iterations=300, iterations=30), robots=10,
                 world="t12_w01", seed=7)
    assert a[0] == b[0]
    assert a[1] == b[1]


def test_physics_episode_stays_valid():
    metrics, _ = _episode(LookaheadAllocator(plan_iterations=200, iterations=20), robots=5,
                          world="t06_w01", seed=1, motion="physics")
    assert metrics["all_tasks_complete"]


def test_planning_model_is_the_kinematic_env():
    """Greedy completed in the planning model from the first decision gives the completion
    time of greedy's kinematic episode, and its lists executed by :func:`simulate` too."""
    greedy = policies.make_allocator("greedy")
    env = _env(greedy, robots=10, world="t12_w00")
    expected = policies.rollout(env, greedy, seed=0)["completion_time"]
    obs, infos = env.reset(seed=0)
    snap = snapshot(tuple(env.possible_agents), obs, with_boards(env, infos))
    state = plan_state(snap, speed=0.5, dwell=0.0)
    lists: list[list[int]] = [[] for _ in range(state.m)]
    makespan, _ = greedy_completion(state, lists)
    assert makespan == pytest.approx(expected, abs=1e-6)
    assert execute(state, lists)[0] == pytest.approx(expected, abs=1e-6)
    assert sum(map(len, lists)) == int(snap.board.remaining.sum())


def test_simultaneous_free_robots_never_share_a_claim(kit):
    # both robots nearest task 0; the plan may want both there but only one may claim it
    obs, infos, team = kit.board_point([[0, 0], [0.1, 0]], [[1, 0], [5, 0]], remaining=[2, 1])
    d = kit.decide(LookaheadAllocator(plan_iterations=100, iterations=10), obs, infos, team)
    claimed = [a for a in d.actions.values() if a > 0]
    assert len(claimed) == len(set(claimed)) >= 1


def test_holders_and_retirement(kit):
    # robot 1 drives to task 0 (its last inspection); robot 0 takes task 1; robot 2 is of no use
    obs, infos, team = kit.board_point([[0, 0], [0, 5], [9, 9]], [[0, 6], [1, 0]],
                                       remaining=[1, 1], status=[0, 1, 0], task=[-1, 0, -1],
                                       assigned=[1, -1])
    infos["corobot_2"]["board"].inspected[2, 1] = True
    obs["corobot_2"]["action_mask"][2] = 0
    d = kit.decide(LookaheadAllocator(), obs, infos, team)
    assert d.actions == {"corobot_0": 2}
    assert d.retire == ("corobot_2",)
    assert kit.message_counts(d) == {"ACCEPT": 1}
    d = kit.decide(LookaheadAllocator(retire="at_end"), obs, infos, team)
    assert d.retire == ()


@pytest.mark.parametrize("name, match", [
    ("lookahead[candidates=0]", "candidates"),
    ("lookahead[plan_iterations=-1]", "plan_iterations"),
    ("lookahead[iterations=-5]", "iterations"),
    ("lookahead[iterations=2.5]", "iterations"),
    ("lookahead[start=best]", "start"),
    ("lookahead[retire=never]", "retire"),
    ("lookahead[uncross=yes]", "uncross"),
    ("lookahead[uncross=1]", "uncross"),
])
def test_bad_options_are_refused_by_name(name, match):
    with pytest.raises(ValueError, match=match):
        policies.make_allocator(name)


def test_registry_and_no_distributed_mode():
    assert isinstance(policies.make_allocator("lookahead"), LookaheadAllocator)
    assert policies.canonical_name("lookahead[candidates=4,retire=when_useless]") == "lookahead"
    with pytest.raises(TypeError, match="coordination='ideal'"):
        as_distributed(LookaheadAllocator())


def test_state_reads_holders_and_inspections(kit):
    obs, infos, team = kit.board_point([[0, 0], [0, 4]], [[0, 2], [3, 0]], remaining=[2, 1],
                                       status=[Status.FREE, Status.ASSIGNED], task=[-1, 0],
                                       assigned=[1, -1])
    snap = snapshot(team.agents, obs, infos)
    state = plan_state(snap, speed=1.0, dwell=0.0)
    assert state.need == [1, 1]
    assert state.ready == [0.0, 2.0] and state.holding == [-1, 0]
    assert 0 in state.banned[1] and not state.banned[0]
    assert np.isclose(execute(state, [[0, 1], []])[0], 2.0 + 2.0 + np.hypot(3, 2))


def test_crossing_legs_by_hand():
    p = lambda x, y: np.array([x, y], dtype=float)  # noqa: E731
    assert crosses(p(0, 0), p(2, 2), p(2, 0), p(0, 2))  # an X
    assert not crosses(p(0, 0), p(0, 2), p(2, 0), p(2, 2))  # parallel
    assert not crosses(p(0, 0), p(1, 1), p(2, 0), p(1.5, 0.5))  # would meet beyond the ends
    assert not crosses(p(0, 0), p(1, 1), p(1, 1), p(2, 0))  # touch at an end: no swap


def test_crossing_claims_are_swapped_only_where_both_may_take_the_other_task():
    robots = np.array([[0.0, 0.0], [2.0, 0.0], [5.0, 0.0]])
    tasks = np.array([[2.0, 2.0], [0.0, 2.0], [5.0, 3.0]])
    every = np.ones((3, 3), dtype=bool)
    claims = [(0, 0), (1, 1), (2, 2)]  # robots 0 and 1 cross; robot 2 drives apart
    assert uncrossed(claims, robots, tasks, every) == [(0, 1), (1, 0), (2, 2)]
    before = sum(np.hypot(*(robots[r] - tasks[j])) for r, j in claims)
    after = sum(np.hypot(*(robots[r] - tasks[j])) for r, j in uncrossed(claims, robots,
                                                                         tasks, every))
    assert after < before
    inspected = every.copy()
    inspected[1, 0] = False  # robot 1 inspected task 0 already: no swap
    assert uncrossed(claims, robots, tasks, inspected) == claims
    # a chain: three robots in a row, tasks in the mirrored order; ends with no crossing
    robots3 = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    tasks3 = np.array([[2.0, 3.0], [1.0, 3.0], [0.0, 3.0]])
    out = uncrossed([(0, 0), (1, 1), (2, 2)], robots3, tasks3, every)
    for x in range(3):
        for y in range(x + 1, 3):
            (ra, ja), (rb, jb) = out[x], out[y]
            assert not crosses(robots3[ra], tasks3[ja], robots3[rb], tasks3[jb])
    assert sorted(j for _, j in out) == [0, 1, 2]


def test_uncross_option_changes_only_the_claims_not_their_validity():
    a, _ = _episode(LookaheadAllocator(plan_iterations=300, iterations=30, uncross=False),
                    robots=10, world="t12_w01", seed=7)
    b, _ = _episode(LookaheadAllocator(plan_iterations=300, iterations=30), robots=10,
                    world="t12_w01", seed=7)
    assert a["all_tasks_complete"] and b["all_tasks_complete"]
    assert "uncross=True" in repr(LookaheadAllocator())
