"""Decision statistics: the claims log, the skip share, the agreement with greedy."""

from __future__ import annotations

import math

import numpy as np
import pytest

import policies
from policies.common.stats import ClaimRecord, DecisionStats, skip_share

from .test_spatial_queue import ROBOT, TASKS


def record(distance, nearest_free, nearest=None):
    return ClaimRecord(time=0.0, robot=0, task=0, distance=distance,
                       nearest=nearest_free if nearest is None else nearest,
                       nearest_free=nearest_free, options=3, tasks_left=3)


def test_skip_share_of_a_hand_made_log():
    # four claims: one takes a task 3 m away while a free one is 2 m away (a skip); one ties
    # within the 1 mm tolerance; two take their nearest free task, one of them after a nearer
    # task went to another robot in the same decision (nearest 1 m, nearest free 2 m)
    log = [record(3.0, 2.0), record(2.0005, 2.0), record(1.0, 1.0), record(2.0, 2.0, 1.0)]
    assert [c.skips for c in log] == [True, False, False, False]
    assert skip_share(log) == 0.25
    assert math.isnan(skip_share([]))


def test_spatial_queue_skips_and_disagrees_with_greedy(kit):
    """The robot at (3, 4) that inspected tau2 (see test_spatial_queue): TM claims tau0,
    5 m away, while tau1 is free 4 m away: one claim, one skip; greedy claims tau1."""
    obs, infos, team = kit.board_point([ROBOT], TASKS, inspected=[[0, 0, 1]])
    tm = policies.make_allocator("spatial_queue")
    kit.decide(tm, obs, infos, team)
    (claim,) = tm.decision_stats.claims
    assert (claim.robot, claim.task, claim.options, claim.tasks_left) == (0, 0, 2, 3)
    assert (claim.distance, claim.nearest, claim.nearest_free) == pytest.approx((5, 4, 4))
    assert tm.stats() == {"claims": 1, "skip_share": 1.0, "rounds": 1,
                          "rounds_as_greedy": 0.0, "claims_as_greedy": 0.0}
    dg = policies.make_allocator("greedy")
    kit.decide(dg, obs, infos, team)
    assert dg.stats() == {"claims": 1, "skip_share": 0.0, "rounds": 1,
                          "rounds_as_greedy": 1.0, "claims_as_greedy": 1.0}


def test_auction_differs_from_greedy_without_skipping(kit):
    """A at (0, 0): t0 1 m, t1 1.5 m; B at (2.1, 0): t0 1.1 m, t1 2.58 m. Greedy gives the
    closest pair A-t0 first, then B-t1 (3.58 m in all). The auction: A bids on t0
    1 - 1/1.5 + eps = 0.334, B bids 1/1.1 - 1/2.58 + eps = 0.523 and wins; A rebids on t1
    (utility 0.667 > 1 - 0.523): A-t1, B-t0. A's nearest task went to B in the same
    decision, so A skips nothing, yet the round is not greedy's."""
    obs, infos, team = kit.board_point([[0, 0], [2.1, 0]], [[1, 0], [0, 1.5]])
    ra = policies.make_allocator("auction")
    d = kit.decide(ra, obs, infos, team)
    assert d.actions == {"corobot_0": 2, "corobot_1": 1}
    a, b = sorted(ra.decision_stats.claims, key=lambda c: c.robot)
    assert (a.distance, a.nearest, a.nearest_free) == pytest.approx((1.5, 1.0, 1.5))
    assert ra.stats() == {"claims": 2, "skip_share": 0.0, "rounds": 1,
                          "rounds_as_greedy": 0.0, "claims_as_greedy": 0.0}


def test_rounds_without_eligible_pairs_do_not_count(kit):
    obs, infos, team = kit.board_point([[0, 0]], [[1, 0]], status=[1], task=[0],
                                       assigned=[0])
    dg = policies.make_allocator("greedy")
    kit.decide(dg, obs, infos, team)
    s = dg.stats()
    assert (s["claims"], s["rounds"]) == (0, 0) and math.isnan(s["skip_share"])


def test_stats_reset_with_the_episode_and_log_is_plain(kit):
    obs, infos, team = kit.board_point([ROBOT], TASKS)
    alloc = policies.make_allocator("greedy")
    kit.decide(alloc, obs, infos, team)
    assert alloc.stats()["claims"] == 1
    log = alloc.decision_stats.log()
    assert log[0]["task"] == 2 and isinstance(log[0]["distance"], float)
    alloc.reset(team)
    assert alloc.stats()["claims"] == 0 and alloc.decision_stats == DecisionStats()
    assert np.isnan(alloc.stats()["claims_as_greedy"])
