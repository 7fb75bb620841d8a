"""CBBA's scoring model, phase 1 and the ideal mode's consensus: insertion scores against a
brute force, warped bids, at most one slot of a task per robot, conflict-free convergence,
and agreement with the sequential greedy assignment (which CBBA reaches with diminishing
bids) computed by brute force on tiny problems."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_env import Status
from policies.cbba.allocator import CBBAProblem, cbba_problem, complete_graph_cbba
from policies.cbba.bundle import NOBODY, Bundle, build, float32
from policies.cbba.path import PathModel


def model(start=(0.0, 0.0), t0=0.0, tasks=((1.0, 0.0),), release=None, speed=1.0, dwell=0.0):
    txy = np.asarray(tasks, float)
    rel = np.full(len(txy), -np.inf) if release is None else np.asarray(release, float)
    return PathModel(start_xy=np.asarray(start, float), start_time=t0, task_xy=txy,
                     release=rel, speed=speed, dwell=dwell)


def test_schedule_drives_straight_lines_waits_for_releases_and_dwells():
    pm = model(tasks=[(3.0, 4.0), (3.0, 0.0)], release=[-np.inf, 20.0], dwell=1.0, t0=2.0)
    done, slack = pm.schedule([0, 1])
    assert done == pytest.approx([2.0 + 5.0 + 1.0, 20.0 + 4.0 + 1.0])
    assert slack == pytest.approx([0.0, 12.0])


@pytest.mark.parametrize("seed", range(12))
def test_insertion_scores_match_a_brute_force(seed):
    """Every marginal score and best position equals the score difference of the path with
    the task inserted at each place, recomputed from scratch (releases and dwell on)."""
    rng = np.random.default_rng(seed)
    n = 6
    tasks = rng.uniform(-10, 10, (n, 2))
    release = np.where(rng.random(n) < 0.4, rng.uniform(0, 40, n), -np.inf)
    pm = model(start=rng.uniform(-10, 10, 2), t0=3.0, tasks=tasks, release=release,
               speed=0.5, dwell=float(rng.choice([0.0, 2.0])))
    path = [int(j) for j in rng.permutation(n)[:3]]
    cands = np.array([j for j in range(n) if j not in path])
    gain, pos = pm.insertion(path, cands)
    base = pm.score(path)
    for k, j in enumerate(cands.tolist()):
        brute = [pm.score(path[:p] + [j] + path[p:]) - base for p in range(len(path) + 1)]
        assert gain[k] == pytest.approx(max(brute), abs=1e-6)
        assert brute[int(pos[k])] == pytest.approx(max(brute), abs=1e-6)


def test_bids_are_warped_to_never_rise_along_a_bundle():
    """Task 2 lies between the start and task 1: added after task 1 its true marginal score
    exceeds task 1's bid; its bid is capped at that."""
    pm = model(tasks=[(-3.0, 0.0), (10.0, 0.0), (9.0, 0.0)])
    b = Bundle(0, 1)
    y, z = np.zeros(3), np.full(3, NOBODY)
    open_items, allowed = np.ones(3, bool), np.array([True, True, False])
    added = build(b, pm, y, z, open_items, allowed, max_bundle=3)
    bids = [bid for _, bid in added]
    allowed[2] = True
    added += build(b, pm, y, z, open_items, allowed, max_bundle=3)
    bids = [bid for _, bid in added]
    assert [it for it, _ in added] == [0, 1, 2]
    assert all(a >= b_ for a, b_ in zip(bids, bids[1:]))
    true_gain = pm.score(b.path_tasks()) - pm.score([t for t in b.path_tasks() if t != 2])
    assert true_gain > bids[1]  # the cap bit
    assert bids[2] == bids[1]


def test_a_bundle_takes_one_slot_of_a_task_the_cheapest_it_can_win():
    """Task 0 has three slots: two held by bids it beats (4 and 7) and one it cannot (bid
    1e6). It takes the one at 4, and no second slot of task 0."""
    pm = model(tasks=[(1.0, 0.0)])
    b = Bundle(2, 3)
    y = np.array([1e6, 7.0, 4.0])
    z = np.array([0, 1, 3])
    added = build(b, pm, y, z, np.ones(3, bool), np.ones(1, bool), max_bundle=5)
    assert added == [(2, float32(1e5 - 1.0))]


def test_ties_go_to_the_lower_robot_index():
    pm = model(tasks=[(1.0, 0.0)])
    bid = float32(1e5 - 1.0)
    for robot, holder, wins in ((1, 2, True), (2, 1, False)):
        b = Bundle(robot, 1)
        added = build(b, pm, np.array([bid]), np.array([holder]), np.ones(1, bool),
                      np.ones(1, bool), 3)
        assert bool(added) == wins


# ------------------------------------------------------------------ the ideal consensus
def problem(robot_xy, task_xy, slots_open, speed=1.0):
    """A CBBA problem: free robots at ``robot_xy``, tasks with ``slots_open`` inspections."""
    rxy, txy = np.asarray(robot_xy, float), np.asarray(task_xy, float)
    m, n = len(rxy), len(txy)
    q = max(m, 1)
    open_items = (np.arange(q)[None, :] < np.asarray(slots_open)[:, None]).reshape(-1)
    models = {r: PathModel(start_xy=rxy[r], start_time=0.0, task_xy=txy,
                           release=np.full(n, -np.inf), speed=speed) for r in range(m)}
    allowed = np.ones((m, n), bool) & (np.asarray(slots_open) > 0)[None, :]
    return CBBAProblem(models, allowed, open_items, q)


def assignment(result, slots):
    """robot -> sorted tasks of its bundle."""
    return {r: sorted(it // slots for it in b.items) for r, b in result.bundles.items()}


def check_conflict_free(result, slots):
    owners = {}
    for r, b in result.bundles.items():
        tasks = [it // slots for it in b.items]
        assert len(tasks) == len(set(tasks)), f"robot {r} won two slots of a task: {b.items}"
        for it in b.items:
            assert it not in owners, f"item {it} won by {owners[it]} and {r}"
            owners[it] = r
            assert result.z[it] == r
    assert set(np.flatnonzero(result.z != NOBODY).tolist()) == set(owners)


def test_two_robots_two_tasks_each_takes_its_own():
    p = problem([[0, 0], [10, 0]], [[1, 0], [9, 0]], [1, 1])
    res = complete_graph_cbba(p, max_bundle=2)
    assert res.converged
    check_conflict_free(res, p.slots)
    assert assignment(res, p.slots) == {0: [0], 1: [1]}


def test_a_task_with_two_inspections_goes_to_two_distinct_robots():
    p = problem([[0, 0], [1, 0], [2, 0]], [[0.5, 0], [20, 0]], [2, 1])
    res = complete_graph_cbba(p, max_bundle=1)
    assert res.converged
    check_conflict_free(res, p.slots)
    got = assignment(res, p.slots)
    assert sorted(r for r, t in got.items() if t == [0]) == [0, 1]  # the two nearest
    assert got[2] == [1]


def test_the_round_cap_still_leaves_a_conflict_free_state():
    rng = np.random.default_rng(3)
    p = problem(rng.uniform(-9, 9, (6, 2)), rng.uniform(-9, 9, (8, 2)), rng.integers(1, 4, 8))
    capped = complete_graph_cbba(p, max_bundle=4, max_rounds=1)
    assert not capped.converged and capped.rounds == 1
    check_conflict_free(capped, p.slots)
    full = complete_graph_cbba(p, max_bundle=4)
    assert full.converged
    check_conflict_free(full, p.slots)


def sequential_greedy(p, max_bundle):
    """The sequential greedy assignment, by brute force: repeatedly give the (robot, task)
    pair of best bid (the marginal score, every insertion place tried, capped at the robot's
    previous bid) to that robot, while the task has a slot left and the robot room."""
    m, n = p.allowed.shape
    left = p.open_items.reshape(n, p.slots).sum(axis=1)
    paths = {r: [] for r in p.models}
    cap = dict.fromkeys(p.models, np.inf)
    while True:
        best = None
        for r, pm in p.models.items():
            if len(paths[r]) >= max_bundle:
                continue
            for j in range(n):
                if not p.allowed[r, j] or left[j] == 0 or j in paths[r]:
                    continue
                base = pm.score(paths[r])
                options = [paths[r][:k] + [j] + paths[r][k:] for k in range(len(paths[r]) + 1)]
                gains = [pm.score(o) - base for o in options]
                g = max(gains)
                bid = float32(min(g, cap[r]))
                if bid > 0 and (best is None or (bid, g) > (best[0], best[1])):
                    best = (bid, g, r, j, options[int(np.argmax(gains))])
        if best is None:
            return {r: sorted(path) for r, path in paths.items()}
        bid, _, r, j, path = best
        paths[r], cap[r] = path, bid
        left[j] -= 1


@pytest.mark.parametrize(("seed", "m", "n", "bundle"),
                         [(s, m, n, b) for s in range(8) for m, n, b in
                          ((2, 3, 2), (3, 3, 2), (3, 2, 3), (4, 3, 1))])
def test_ideal_consensus_matches_the_sequential_greedy_brute_force(seed, m, n, bundle):
    rng = np.random.default_rng(seed)
    p = problem(rng.uniform(-9, 9, (m, 2)), rng.uniform(-9, 9, (n, 2)),
                rng.integers(1, m + 1, n), speed=0.5)
    res = complete_graph_cbba(p, max_bundle=bundle)
    assert res.converged
    check_conflict_free(res, p.slots)
    assert assignment(res, p.slots) == sequential_greedy(p, bundle)


def test_a_busy_robot_plans_from_its_task_and_nobody_bids_for_held_tasks(kit):
    """Robot 1 holds task 0 (3 m away, speed 1: done at t = 3): it plans from there. Task
    0's other slot is not for bidding while it is held; task 1 goes to robot 1, which will
    be next to it (1 m from task 0) before robot 0 (7 m away) could be."""
    obs, infos, team = kit.board_point([[0, 0], [3, 0]], [[6, 0], [7, 0]], [2, 1],
                                       status=[Status.FREE, Status.ASSIGNED],
                                       task=[-1, 0], assigned=[1, -1])
    board = infos["corobot_0"]["board"]
    p = cbba_problem(board, np.ones(2, bool), speed=1.0, dwell=0.0)
    assert p.models[1].start_time == pytest.approx(3.0)
    assert p.models[1].start_xy.tolist() == [6.0, 0.0]
    assert not p.allowed[:, 0].any()  # held: no bids
    assert p.open_items.reshape(2, 2).sum(axis=1).tolist() == [1, 1]  # one slot left of 0
    res = complete_graph_cbba(p)
    assert assignment(res, p.slots) == {0: [], 1: [1]}
    with_plans = cbba_problem(board, np.ones(2, bool), 1.0, 0.0, plan_held=True)
    assert with_plans.allowed[0, 0] and not with_plans.allowed[1, 0]
