"""Spatial queue (Algorithm 1): transition matrix, scores, chain reaction, messages."""

from __future__ import annotations

import numpy as np
import pytest

from policies.spatial_queue import (
    MATRICES,
    SpatialQueueAllocator,
    spatial_queue_assign,
    task_scores,
    transition_matrix,
)

# Three tasks on a 3-4-5 triangle: tau0 = (0, 0), tau1 = (3, 0), tau2 = (0, 4);
# d01 = 3, d02 = 4, d12 = 5 (m).
TASKS = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
# Row 0: 1/3 and 1/4 sum to 7/12, so pi01 = (1/3)/(7/12) = 4/7, pi02 = (1/4)/(7/12) = 3/7.
# Row 1: 1/3 and 1/5 sum to 8/15, so pi10 = 5/8, pi12 = 3/8.
# Row 2: 1/4 and 1/5 sum to 9/20, so pi20 = 5/9, pi21 = 4/9.
M_HAND = np.array([[0, 4 / 7, 3 / 7], [5 / 8, 0, 3 / 8], [5 / 9, 4 / 9, 0]])
# A robot at (3, 4) is 5, 4 and 3 m from tau0, tau1, tau2: V = (1/5, 1/4, 1/3).
# (V M)_0 = V1 pi10 + V2 pi20 = 5/32 + 5/27 = 295/864
# (V M)_1 = V0 pi01 + V2 pi21 = 4/35 + 4/27 = 248/945
# (V M)_2 = V0 pi02 + V1 pi12 = 3/35 + 3/32 = 201/1120
# scores V M + V = (295/864 + 1/5, 248/945 + 1/4, 201/1120 + 1/3)
#                = (0.541435, 0.512434, 0.512798): tau0, the farthest task, heads the queue
# because it is close to both others; then tau2, then tau1.
ROBOT = np.array([3.0, 4.0])
SCORES_HAND = np.array([295 / 864 + 1 / 5, 248 / 945 + 1 / 4, 201 / 1120 + 1 / 3])


def test_transition_matrix_hand_worked():
    M = transition_matrix(TASKS)
    np.testing.assert_allclose(M, M_HAND, rtol=1e-12)
    np.testing.assert_array_equal(np.diag(M), 0.0)
    np.testing.assert_allclose(M.sum(axis=1), 1.0)


def test_scores_hand_worked():
    s = task_scores(ROBOT, TASKS)
    np.testing.assert_allclose(s, SCORES_HAND, rtol=1e-12)
    assert list(np.argsort(-s)) == [0, 2, 1]
    # (m, 2) robots give (m, n) scores, row by row the same
    both = task_scores(np.array([ROBOT, [0.0, -1.0]]), TASKS)
    np.testing.assert_allclose(both[0], SCORES_HAND, rtol=1e-12)


def test_completed_task_probabilities_redistributed():
    """Rebuilding without tau0 equals zeroing its column and renormalising the rows."""
    M = transition_matrix(TASKS)
    zeroed = M[1:, 1:] / M[1:, 1:].sum(axis=1, keepdims=True)
    np.testing.assert_allclose(transition_matrix(TASKS[1:]), zeroed)
    np.testing.assert_allclose(transition_matrix(TASKS[1:]), [[0, 1], [1, 0]])


def test_single_task_has_no_lookahead():
    np.testing.assert_array_equal(transition_matrix([[1.0, 2.0]]), [[0.0]])
    np.testing.assert_allclose(task_scores(np.array([1.0, 6.0]), [[1.0, 2.0]]), [1 / 4])
    assert transition_matrix(np.zeros((0, 2))).shape == (0, 0)


def test_robot_on_a_task_stays_finite_and_follows_its_row():
    s = task_scores(TASKS[0], TASKS, min_distance=0.1)
    assert np.isfinite(s).all()
    # V = (1/0.1, 1/3, 1/4) = (10, 1/3, 1/4): the look-ahead is dominated by 10 * pi0j
    np.testing.assert_allclose(s[1], 10 * 4 / 7 + (1 / 4) * 4 / 9 + 1 / 3)
    np.testing.assert_allclose(s[2], 10 * 3 / 7 + (1 / 3) * 3 / 8 + 1 / 4)


def test_coincident_tasks_point_at_each_other():
    xy = np.array([[0.0, 0.0], [0.0, 0.0], [4.0, 0.0]])
    M = transition_matrix(xy, min_distance=0.1)
    assert np.isfinite(M).all()
    np.testing.assert_allclose(M.sum(axis=1), 1.0)
    # task 0 sees task 1 at 0.1 m and task 2 at 4 m: pi01 = 10 / (10 + 1/4)
    np.testing.assert_allclose(M[0, 1], 10 / 10.25)
    assert M[0, 1] > M[0, 2] and M[1, 0] > M[1, 2]


def test_chain_reaction_loser_moves_down_its_queue():
    """Robot B at (0, -1) outbids A at (3, 4) for tau0 (1.309 vs 0.541); A's next entry is
    tau2 (0.513 > 0.512 for tau1), so A rebids once."""
    robots = np.array([ROBOT, [0.0, -1.0]])
    res = spatial_queue_assign(robots, TASKS, np.ones((2, 3), bool))
    assert res.assignment.tolist() == [2, 0]
    assert res.bids.tolist() == [2, 1]


def test_queue_filters_occupied_and_inspected_tasks():
    eligible = np.array([[False, True, True]])  # tau0 occupied
    assert spatial_queue_assign(ROBOT[None], TASKS, eligible).assignment.tolist() == [2]
    eligible = np.array([[False, True, False]])
    assert spatial_queue_assign(ROBOT[None], TASKS, eligible).assignment.tolist() == [1]
    none = spatial_queue_assign(ROBOT[None], TASKS, np.zeros((1, 3), bool))
    assert none.assignment.tolist() == [-1] and none.bids.tolist() == [0]


def test_allocator_claims_messages_and_waits(kit):
    obs, infos, team = kit.board_point([ROBOT, [0.0, -1.0], [9.0, 9.0], [8.0, 8.0]], TASKS,
                                   status=[0, 0, 0, 1], task=[-1, -1, -1, 1],
                                   assigned=[-1, 3, -1],
                                   inspected=[[0, 0, 0], [0, 0, 0], [1, 1, 1], [0, 0, 0]],
                                   events=[(1.0, "inspection", 2, 1)])
    d = kit.decide(SpatialQueueAllocator(), obs, infos, team)
    # tau1 is held by robot 3: robots 0 and 1 split tau0 / tau2; robot 2 inspected every
    # task, so its queue is empty and it sends no bid
    assert d.actions == {"corobot_0": 3, "corobot_1": 1}
    c = kit.counts(d)
    assert c[("corobot_0", "BID")] == 2 and c[("corobot_1", "BID")] == 1
    assert ("corobot_2", "BID") not in c
    assert c[("corobot_0", "ACCEPT")] == c[("corobot_1", "ACCEPT")] == 1
    assert c[("corobot_2", "PERFORMED")] == 1
    assert kit.message_counts(d) == {"PERFORMED": 1, "BID": 3, "ACCEPT": 2}


def test_each_robot_drops_the_tasks_it_inspected(kit):
    """``matrix="own"``: after robot 0 inspected tau0, its matrix holds tau1 and tau2 only:
    [[0, 1], [1, 0]],
    so both score V1 + V2 = 1/4 + 1/3 and the tie goes to the nearer tau2 (3 m; tau1 is 4 m
    away). Robot 1, far off at (-20, -20), keeps the full matrix of the three tasks."""
    both = task_scores(np.array([ROBOT, [-20.0, -20.0]]), TASKS,
                       in_matrix=[[False, True, True], [True, True, True]])
    np.testing.assert_allclose(both[0], [0, 1 / 4 + 1 / 3, 1 / 4 + 1 / 3])
    np.testing.assert_allclose(both[1], task_scores(np.array([-20.0, -20.0]), TASKS))
    obs, infos, team = kit.board_point([ROBOT, [-20.0, -20.0]], TASKS,
                                       inspected=[[1, 0, 0], [0, 0, 0]])
    d = kit.decide(SpatialQueueAllocator(matrix="own"), obs, infos, team)
    assert d.actions["corobot_0"] == 3


# The two readings of which tasks the matrix holds, on the 3-4-5 triangle. The robot at
# (3, 4) has inspected tau2 (the board still needs tau2 from others).
#
# matrix="incomplete": one matrix over every incomplete task, tau2 included, shared by all
# robots: M = M_HAND, V = (1/5, 1/4, 1/3), scores = SCORES_HAND = (0.541435, 0.512434,
# 0.512798). The queue drops tau2 (inspected by me, Algorithm 1 line 8): tau0 (0.5414) before
# tau1 (0.5124); the robot claims tau0 (action 1), the farther task, pulled by tau2's row of M
# (pi20 = 5/9 > pi21 = 4/9) and by its own V2 = 1/3 in the look-ahead.
#
# matrix="own": the robot's matrix leaves tau2 out: over {tau0, tau1} it is [[0, 1], [1, 0]]
# and V = (1/5, 1/4), so (V M)_0 = V1 = 1/4 and (V M)_1 = V0 = 1/5: both score
# 1/5 + 1/4 = 9/20 = 0.45. The tie goes to the nearer task, tau1 (4 m; tau0 is 5 m away):
# action 2.
INSPECTED_TAU2 = [[0, 0, 1]]


def test_incomplete_matrix_keeps_the_tasks_i_inspected(kit):
    np.testing.assert_allclose(task_scores(ROBOT, TASKS), SCORES_HAND, rtol=1e-12)
    obs, infos, team = kit.board_point([ROBOT], TASKS, inspected=INSPECTED_TAU2)
    d = kit.decide(SpatialQueueAllocator(matrix="incomplete"), obs, infos, team)
    assert d.actions == {"corobot_0": 1}
    assert kit.decide(SpatialQueueAllocator(), obs, infos, team).actions == d.actions  # default


def test_own_matrix_drops_the_tasks_i_inspected(kit):
    own = task_scores(ROBOT, TASKS, in_matrix=[True, True, False])
    np.testing.assert_allclose(own, [9 / 20, 9 / 20, 0.0], rtol=1e-12)
    obs, infos, team = kit.board_point([ROBOT], TASKS, inspected=INSPECTED_TAU2)
    d = kit.decide(SpatialQueueAllocator(matrix="own"), obs, infos, team)
    assert d.actions == {"corobot_0": 2}


def test_incomplete_matrix_is_shared_by_all_robots(kit):
    """Robot 0 at (3, 4) inspected tau2, robot 1 at (0, -1) inspected tau0 and tau1. With one
    shared matrix each robot's scores are V_r M_HAND + V_r, whatever it inspected; robot 1
    may only take tau2, robot 0 takes the head of its queue, tau0 (0.5414, as above). With
    "own" robot 1's matrix is tau2 alone ([[0]], no look-ahead) and robot 0 takes tau1 as
    above."""
    robots = [ROBOT, [0.0, -1.0]]
    obs, infos, team = kit.board_point(robots, TASKS, inspected=[[0, 0, 1], [1, 1, 0]])
    assert kit.decide(SpatialQueueAllocator(), obs, infos, team).actions == {
        "corobot_0": 1, "corobot_1": 3}
    assert kit.decide(SpatialQueueAllocator(matrix="own"), obs, infos, team).actions == {
        "corobot_0": 2, "corobot_1": 3}


@pytest.mark.parametrize("matrix", MATRICES)
def test_a_complete_task_leaves_either_matrix(kit, matrix):
    """tau2 is complete (off the board; lines 12-13 rebuild the matrix): in both readings the
    matrix is [[0, 1], [1, 0]] over tau0 and tau1, both score 1/5 + 1/4 and the nearer tau1
    (4 m) wins."""
    obs, infos, team = kit.board_point([ROBOT], TASKS, [1, 1, 0])
    d = kit.decide(SpatialQueueAllocator(matrix=matrix), obs, infos, team)
    assert d.actions == {"corobot_0": 2}


@pytest.mark.parametrize("matrix", MATRICES)
def test_a_held_task_stays_in_either_matrix(kit, matrix):
    """tau0 is held by robot 1 (it frees up later): it stays in the matrix and pulls the
    look-ahead, but not in the queue. Robot 0 scores tau1 0.512434 and tau2 0.512798 (the
    full matrix, SCORES_HAND) and claims tau2 (action 3) in both readings."""
    obs, infos, team = kit.board_point([ROBOT, [0.0, 0.5]], TASKS, status=[0, 1],
                                       task=[-1, 0], assigned=[1, -1, -1])
    d = kit.decide(SpatialQueueAllocator(matrix=matrix), obs, infos, team)
    assert d.actions == {"corobot_0": 3}


def test_unknown_matrix_is_an_error_naming_it():
    with pytest.raises(ValueError, match="unknown matrix 'mine'.*incomplete, own"):
        SpatialQueueAllocator(matrix="mine")


@pytest.mark.parametrize("seed", range(4))
def test_per_robot_scores_equal_one_matrix_per_robot(seed):
    """The two-product form equals building each robot's matrix on its own."""
    rng = np.random.default_rng(seed)
    robots, tasks = rng.uniform(-9, 9, (6, 2)), rng.uniform(-9, 9, (7, 2))
    keep = rng.random((6, 7)) < 0.7
    scores = task_scores(robots, tasks, in_matrix=keep)
    for r in range(6):
        idx = np.flatnonzero(keep[r])
        want = np.zeros(7)
        if len(idx):
            want[idx] = task_scores(robots[r], tasks[idx])
        np.testing.assert_allclose(scores[r], want, rtol=1e-12, atol=1e-15)


def test_min_distance_must_be_positive():
    with pytest.raises(ValueError, match="min_distance"):
        SpatialQueueAllocator(min_distance=0.0)
