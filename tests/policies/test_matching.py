"""The shared assignment cores against brute force."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from policies.common.matching import distances, greedy_matching, hungarian_assign


def sequential_greedy(key, eligible):
    """Award pairs one at a time in (key, robot, task) order: the reference."""
    m, n = key.shape
    out = np.full(m, -1)
    used = set()
    for _, r, t in sorted((key[r, t], r, t) for r in range(m) for t in range(n)
                          if eligible[r, t]):
        if out[r] < 0 and t not in used:
            out[r] = t
            used.add(t)
    return out


def brute_force_assignment(cost, eligible):
    """(pairs used, total cost) of the best assignment by enumeration: most pairs, then
    least cost."""
    m, n = cost.shape
    best = (0, 0.0)
    for k in range(1, min(m, n) + 1):
        for rows in itertools.combinations(range(m), k):
            for cols in itertools.permutations(range(n), k):
                if all(eligible[r, c] for r, c in zip(rows, cols)):
                    total = sum(cost[r, c] for r, c in zip(rows, cols))
                    if (-k, total) < (-best[0], best[1]):
                        best = (k, total)
    return best


matrices = st.integers(1, 5).flatmap(lambda m: st.integers(1, 5).flatmap(
    lambda n: st.tuples(
        st.lists(st.integers(0, 6), min_size=m * n, max_size=m * n),  # small ints: ties
        st.lists(st.booleans(), min_size=m * n, max_size=m * n),
        st.just((m, n)))))


@settings(max_examples=150, deadline=None)
@given(matrices)
def test_greedy_matching_equals_sequential_greedy(data):
    values, mask, shape = data
    key = np.array(values, float).reshape(shape)
    eligible = np.array(mask).reshape(shape)
    res = greedy_matching(key, eligible)
    np.testing.assert_array_equal(res.assignment, sequential_greedy(key, eligible))
    up = greedy_matching(-key, eligible, maximize=True)
    np.testing.assert_array_equal(up.assignment, res.assignment)
    # every robot with an eligible task bids at least once; nobody else bids
    np.testing.assert_array_equal(res.bids > 0, eligible.any(axis=1))
    assert (res.bids <= eligible.sum(axis=1)).all()


@settings(max_examples=100, deadline=None)
@given(matrices)
def test_hungarian_assign_equals_brute_force(data):
    values, mask, shape = data
    cost = np.array(values, float).reshape(shape)
    eligible = np.array(mask).reshape(shape)
    a = hungarian_assign(cost, eligible)
    got = [(r, t) for r, t in enumerate(a) if t >= 0]
    assert all(eligible[r, t] for r, t in got)
    assert len({t for _, t in got}) == len(got)
    k, total = brute_force_assignment(cost, eligible)
    assert len(got) == k
    assert sum(cost[r, t] for r, t in got) == total


def test_greedy_bids_count_rebids():
    """The bid chain by hand (lowest cost first). R0-T0 (1) and R3-T3 (1) go first. R1's bid
    for T0 (2) finds T0 taken: it rebids T1 (3). R2's bid for T3 (2.4) finds T3 taken: it
    rebids T1 (2.5), which beats R1's 3. R1 rebids again, T2 (4). Bids: 1, 3, 2, 1."""
    key = np.array([[1, 9, 9, 9], [2, 3, 4, 9], [9, 2.5, 9, 2.4], [9, 9, 9, 1]], float)
    res = greedy_matching(key, np.ones((4, 4), bool))
    assert res.assignment.tolist() == [0, 2, 1, 3]
    assert res.bids.tolist() == [1, 3, 2, 1]


def test_empty_inputs():
    assert greedy_matching(np.zeros((0, 3)), np.zeros((0, 3), bool)).assignment.shape == (0,)
    assert greedy_matching(np.zeros((2, 0)), np.zeros((2, 0), bool)).assignment.tolist() == [-1, -1]
    assert hungarian_assign(np.ones((2, 2)), np.zeros((2, 2), bool)).tolist() == [-1, -1]
    assert distances(np.zeros((0, 2)), np.ones((3, 2))).shape == (0, 3)
