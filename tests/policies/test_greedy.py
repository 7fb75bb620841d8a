"""Decentralized greedy (Algorithm 2)."""

from __future__ import annotations

import numpy as np

from policies.greedy import GreedyAllocator, greedy_assign


def test_lowest_bid_first_and_rebid():
    """R0 at (0, 0) and R1 at (1, 0) both bid T0 at (2, 0): 2 m and 1 m. R1 proceeds first;
    R0 finds T0 awarded and rebids T1 at (-3, 0), 3 m away."""
    res = greedy_assign([[0, 0], [1, 0]], [[2, 0], [-3, 0]], np.ones((2, 2), bool))
    assert res.assignment.tolist() == [1, 0]
    assert res.bids.tolist() == [2, 1]


def test_greedy_is_myopic():
    """R0 (0, 0), R1 (2.2, 0); T0 (1, 0), T1 (-2, 0). The closest pair R0-T0 (1 m) goes
    first, leaving R1 4.2 m from T1: 5.2 m in all, where 2 + 1.2 = 3.2 m was possible."""
    res = greedy_assign([[0, 0], [2.2, 0]], [[1, 0], [-2, 0]], np.ones((2, 2), bool))
    assert res.assignment.tolist() == [0, 1]


def test_more_robots_than_tasks_leaves_the_farthest_idle():
    res = greedy_assign([[0, 0], [5, 0], [1, 0]], [[0, 1]], np.ones((3, 1), bool))
    assert res.assignment.tolist() == [0, -1, -1]
    assert res.bids.tolist() == [1, 1, 1]  # the losers' queues are empty: no rebid


def test_allocator_messages(kit):
    obs, infos, team = kit.board_point([[0, 0], [1, 0], [5, 5]], [[2, 0], [-3, 0]],
                                       status=[0, 0, 2], task=[-1, -1, -1],
                                       events=[(3.0, "inspection", 2, 0),
                                               (3.0, "inspection", 0, 1)])
    d = kit.decide(GreedyAllocator(), obs, infos, team)
    assert d.actions == {"corobot_0": 2, "corobot_1": 1}
    c = kit.counts(d)
    assert c[("corobot_0", "BID")] == 2 and c[("corobot_1", "BID")] == 1
    assert c[("corobot_0", "ACCEPT")] == 1 and c[("corobot_1", "ACCEPT")] == 1
    assert c[("corobot_2", "PERFORMED")] == 1 and c[("corobot_0", "PERFORMED")] == 1
    assert ("corobot_2", "BID") not in c  # robot 2 is busy inspecting
    assert d.retire == ()


def test_the_snapshots_greedy_round_is_greedy_assign_on_the_eligible_part(kit):
    """The allocator decides with the snapshot's cached round over every robot and task; the
    same assignment and BID counts as ``greedy_assign`` on the robots and tasks that have an
    eligible pair (what it ran before the cache), on random boards."""
    from policies.common.snapshot import snapshot

    rng = np.random.default_rng(7)
    for _ in range(200):
        m, n = int(rng.integers(1, 9)), int(rng.integers(1, 11))
        robots, tasks = rng.uniform(-9, 9, (m, 2)), rng.uniform(-9, 9, (n, 2))
        status = np.where(rng.random(m) < 0.8, 0, 1)
        assigned = np.where(rng.random(n) < 0.2, 0, -1)
        inspected = rng.random((m, n)) < 0.2
        obs, infos, team = kit.board_point(robots, tasks, status=status, assigned=assigned,
                                           inspected=inspected,
                                           task=np.where(status == 1, 0, -1))
        snap = snapshot(team.agents, obs, infos)
        assignment, bids = snap.solve(greedy_assign)
        assert snap.greedy.assignment.tolist() == assignment.tolist()
        assert snap.greedy.bids.tolist() == bids.tolist()
