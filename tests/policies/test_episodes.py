"""Whole episodes of every allocator in the physics: completion without deadlock, no masked
action, no task inspected twice by one robot, determinism."""

from __future__ import annotations

import math
import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import policies
from baselines.worlds import find_worlds

NAMES = list([s.name for s in policies.specs() if s.kind != "learned"])
WORLDS = [p for tier in find_worlds(tasks=[6, 12]).values() for p in tier]
ROBOTS = (5, 10)
# every world with both robot counts (40 episodes), each run by one allocator in rotation so
# that every allocator sees both robot counts and both tiers; the full grid is `slow`
SUBSET = [(w, m, NAMES[(wi + 3 * mi) % len(NAMES)])
          for wi, w in enumerate(WORLDS) for mi, m in enumerate(ROBOTS)]
FULL = [(w, m, name) for w in WORLDS for m in ROBOTS for name in NAMES]


class Checked:
    """Wraps an allocator (duck-typed, not an Allocator subclass) and checks every decision
    against the action masks it was given."""

    def __init__(self, inner):
        self.inner = inner
        self.decisions = []

    def reset(self, team, seed=None):
        self.inner.reset(team, seed=seed)

    def decide(self, observations, infos):
        d = self.inner.decide(observations, infos)
        claims = [a for a in d.actions.values() if a > 0]
        assert len(set(claims)) == len(claims), f"two robots claim one task: {d.actions}"
        for agent, action in d.actions.items():
            assert observations[agent]["action_mask"][action] == 1, (agent, action)
        self.decisions.append(d)
        return d


def run(name, seed=0, **env_kwargs):
    inner = policies.make_allocator(name)
    env = policies.make_env(inner, **env_kwargs)  # with the allocator's retire rule
    alloc = Checked(inner)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        metrics = policies.rollout(env, alloc, seed=seed)
    return env, alloc, metrics


def check_complete(env, metrics):
    assert metrics["all_tasks_complete"] and not metrics["truncated"], metrics
    assert metrics["completion_time"] < env.config.max_time
    pairs = [(agent, task) for _, agent, task in env.inspections]
    assert len(pairs) == len(set(pairs)), "a robot inspected a task twice"
    assert metrics["inspections"] == sum(t.inspections for t in env.world.scenario.tasks)


def _episode(world, m, name):
    env, alloc, metrics = run(name, num_robots=m, task_file=str(world))
    check_complete(env, metrics)
    assert alloc.decisions, "the allocator was never asked"


@pytest.mark.parametrize(("world", "m", "name"), SUBSET,
                         ids=[f"{w.stem}-{m}-{n}" for w, m, n in SUBSET])
def test_worlds_complete(world, m, name):
    _episode(world, m, name)


@pytest.mark.slow
@pytest.mark.parametrize(("world", "m", "name"), FULL,
                         ids=[f"{w.stem}-{m}-{n}" for w, m, n in FULL])
def test_worlds_complete_full_grid(world, m, name):
    _episode(world, m, name)


@st.composite
def scenarios(draw):
    m = draw(st.integers(1, 5))
    n = draw(st.integers(1, 5))
    mode = draw(st.sampled_from(["static", "scheduled", "poisson"]))
    top = min(3, m)
    kwargs = {"num_robots": m, "max_time": 900.0}
    if mode == "poisson":
        kwargs["arrivals"] = {"mode": "poisson", "rate": draw(st.floats(0.02, 0.3)),
                              "max_tasks": n, "initial": draw(st.integers(0, n)),
                              "inspections_range": (1, top)}
    else:
        coord = st.floats(-8.5, 8.5).map(lambda v: round(v, 2))
        kwargs["arrivals"] = mode
        kwargs["tasks"] = [{"x": draw(coord), "y": draw(coord),
                            "inspections": draw(st.integers(1, top)),
                            "arrival_time": draw(st.floats(0, 60)) if mode == "scheduled"
                            else 0.0} for _ in range(n)]
    return draw(st.sampled_from(NAMES)), draw(st.integers(0, 2**16)), kwargs


EXAMPLES = int(os.environ.get("MRTA_HYPOTHESIS_EXAMPLES", "20"))  # more for a deeper search
# the same examples at every run (CI must not turn red by the draw); MRTA_HYPOTHESIS_RANDOM=1
# draws new ones, as the search that found the jam below did
FIXED = not os.environ.get("MRTA_HYPOTHESIS_RANDOM")


@settings(max_examples=EXAMPLES, deadline=None, derandomize=FIXED,
          suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_no_masked_action_on_random_worlds(scenario):
    name, seed, kwargs = scenario
    env, alloc, metrics = run(name, seed=seed, **kwargs)  # Checked asserts the masks
    pairs = [(agent, task) for _, agent, task in env.inspections]
    assert len(pairs) == len(set(pairs))
    assert metrics["all_tasks_complete"], (name, seed, kwargs, metrics)


JAM_TASKS = [{"x": -4.57, "y": 6.62, "inspections": 2}, {"x": 0.0, "y": -3.85, "inspections": 1},
             {"x": 1.3, "y": -4.0, "inspections": 3}]


def test_four_robots_at_two_close_tasks_do_not_jam():
    """Found by the random search above: four greedy robots among two tasks 1.35 m apart.
    A holder's front bumper pressed against a teammate's side, with a free robot behind it
    (so it may not back off) and the teammate's turn in place blocked by the contact: both
    stood still until max_time. With ``controller.avoid_creep`` the pressed teammate creeps
    forward as it turns away, and the episode completes."""
    _, _, metrics = run("greedy", seed=0, num_robots=4, max_time=300.0, tasks=JAM_TASKS)
    assert metrics["all_tasks_complete"] and metrics["completion_time"] < 120.0, metrics


def test_the_jam_comes_back_with_the_contact_rules_before():
    """``avoid_creep=0``, ``avoid_tie_rule="difference"``, ``bump_flip=False``,
    ``avoid_goal_speed=False`` and ``avoid_goal_turn=False`` are the rules of earlier
    versions, and the jam above comes back with them."""
    _, _, metrics = run("greedy", seed=0, num_robots=4, max_time=300.0, tasks=JAM_TASKS,
                        controller={"avoid_creep": 0.0, "avoid_tie_rule": "difference",
                                    "bump_flip": False, "avoid_goal_speed": False,
                                    "avoid_goal_turn": False})
    assert metrics["truncated"] and not metrics["all_tasks_complete"], metrics


def _beside_the_east_wall(rule):
    """One robot heading north 0.62 m from the east wall, its task 5.6 m behind it."""
    env, _, metrics = run("greedy", num_robots=1, max_time=120.0,
                          tasks=[{"x": 8.73, "y": -7.56, "inspections": 1}],
                          start_poses=[(9.38, -2.0, math.pi / 2)],
                          controller={"avoid_tie_rule": rule})
    return metrics["completion_time"], math.hypot(9.38 - 8.73, -2.0 + 7.56) / 0.5


def test_a_robot_beside_a_wall_turns_back_to_its_goal():
    """Found in a 20-robot lookahead episode: a faint front-right reading of the wall alone
    counted as a wall straight ahead and turned the robot right, into the wall, which turned
    it left again: it locked onto the wall and followed it for 40 s, away from its goal. Now
    it turns round within seconds."""
    time, straight = _beside_the_east_wall("both_sides")
    assert time < straight + 3.0


def test_the_wall_following_comes_back_with_the_tie_rule_before():
    time, straight = _beside_the_east_wall("difference")
    assert time > 3 * straight  # it follows the wall to the corner first


def _beside_the_south_wall(turn_rule: bool) -> tuple[float, float]:
    """One robot heading east, slightly south, 0.7 m from the south wall, its task 10.7 m
    away behind it on its left (the pose of a robot traced in a 20-robot lookahead episode)."""
    env, _, metrics = run("greedy", num_robots=1, max_time=300.0,
                          tasks=[{"x": -4.27, "y": -0.28, "inspections": 1}],
                          start_poses=[(1.45, -9.30, -0.18)],
                          controller={"avoid_goal_turn": turn_rule})
    assert metrics["all_tasks_complete"], metrics
    return metrics["completion_time"], math.hypot(1.45 + 4.27, -9.30 + 0.28) / 0.5


def test_a_robot_at_the_edge_of_a_walls_beam_turns_to_its_goal():
    """Found in a 20-robot lookahead episode (88 s lost): the wall at the edge of the
    front-right beam (activation near 0) kept avoidance in control with a turn rate near 0,
    so the robot crept east along the wall at the creep speed, its goal behind it on the
    left. With ``controller.avoid_goal_turn`` avoidance turns it away from the wall at goal
    seeking's rate, toward the goal: it gets there about as fast as a straight line."""
    time, straight = _beside_the_south_wall(True)
    assert time < straight + 3.0


def test_the_creep_along_the_wall_comes_back_with_the_turn_rule_before():
    time, straight = _beside_the_south_wall(False)
    assert time > 3 * straight  # it creeps along the wall to the corner first


SMALL = [{"x": 2.0, "y": -6.0, "inspections": 2}, {"x": -3.0, "y": -2.0, "inspections": 3},
         {"x": 4.0, "y": 1.0, "inspections": 1}, {"x": -1.0, "y": 3.0, "inspections": 2}]


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_actions_and_metrics(name):
    _, a, ma = run(name, seed=7, num_robots=3, tasks=SMALL)
    _, b, mb = run(name, seed=7, num_robots=3, tasks=SMALL)
    assert [d.actions for d in a.decisions] == [d.actions for d in b.decisions]
    assert [d.messages for d in a.decisions] == [d.messages for d in b.decisions]
    assert ma == mb


def test_protocol_messages_go_through_the_radio(kit):
    env, alloc, metrics = run("spatial_queue", num_robots=5, task_file=str(WORLDS[0]))
    sent = {k: int(v.sum()) for k, v in env.world.radio.counts.sent_by_kind.items()}
    total: dict[str, int] = {}
    for d in alloc.decisions:
        for kind, c in kit.message_counts(d).items():
            total[kind] = total.get(kind, 0) + c
    assert total["BID"] == sent["BID"] > 0
    assert total["ACCEPT"] == sent["ACCEPT"] == metrics["inspections"]  # one claim each
    assert total["PERFORMED"] == sent["PERFORMED"] == metrics["inspections"]
    assert metrics["messages_sent"] == sum(sent.values())


def test_lookahead_changes_claims_and_random_is_the_floor():
    """On a 12-task world with 5 robots the look-ahead of the spatial queue changes the
    claims against greedy, and random travels the farthest."""
    world = str(find_worlds(tasks=[12])[12][0])
    runs = {n: run(n, num_robots=5, task_file=world) for n in ("spatial_queue", "greedy",
                                                               "random")}
    claims = {n: [d.actions for d in r[1].decisions] for n, r in runs.items()}
    assert claims["spatial_queue"] != claims["greedy"]
    dist = {n: r[2]["mean_distance"] for n, r in runs.items()}
    assert dist["random"] > max(dist["spatial_queue"], dist["greedy"])
    np.testing.assert_array_less(0, list(dist.values()))


def test_retired_robots_staying_on_the_floor_do_not_block_tasks():
    # with retired_robots="stay" a robot retiring right after its last inspection backs off
    # first (here corobot_2 would otherwise stay 0.33 m from task 4 and block corobot_0)
    env, _, metrics = run("spatial_queue", num_robots=5, max_time=400.0,
                          task_file=str(find_worlds(tasks=[12])[12][0]), retired_robots="stay")
    assert metrics["all_tasks_complete"], "truncated: a retired robot blocks a task"
