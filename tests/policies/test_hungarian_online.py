"""Online Hungarian: minimum total distance over the free robots at every decision."""

from __future__ import annotations

import numpy as np

from policies.hungarian_online import HungarianOnlineAllocator, hungarian_online_assign


def test_beats_greedy_on_the_myopic_case():
    """R0 (0, 0), R1 (2.2, 0); T0 (1, 0), T1 (-2, 0): R0-T1 + R1-T0 = 2 + 1.2 = 3.2 m, against
    5.2 m for the closest-pair-first choice."""
    a = hungarian_online_assign([[0, 0], [2.2, 0]], [[1, 0], [-2, 0]], np.ones((2, 2), bool))
    assert a.tolist() == [1, 0]


def test_respects_eligibility_and_leaves_extra_robots_idle():
    eligible = np.array([[True, False], [True, True], [True, True]])
    a = hungarian_online_assign([[0, 0], [1, 0], [9, 9]], [[0, 1], [1, 1]], eligible)
    assert a.tolist() == [0, 1, -1]


def test_allocator_accepts_only_for_free_robots(kit):
    obs, infos, team = kit.board_point([[0, 0], [2.2, 0], [0, 5]], [[1, 0], [-2, 0]],
                                       status=[0, 0, 1], task=[-1, -1, 0], assigned=[2, -1],
                                       events=[(2.0, "inspection", 0, 1)])
    d = kit.decide(HungarianOnlineAllocator(), obs, infos, team)
    assert d.actions == {"corobot_0": 2}  # T0 is held by robot 2; R0 is nearer T1 than R1
    assert kit.message_counts(d) == {"PERFORMED": 1, "ACCEPT": 1}
