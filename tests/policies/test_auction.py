"""Repeated auctions (Algorithm 3)."""

from __future__ import annotations

import numpy as np
import pytest

from policies.auction import AuctionAllocator, auction_assign, run_auction


def test_hand_worked_auction():
    """Values R0 = (1.0, 0.5), R1 = (0.9, 0.2), epsilon 0.01, prices 0.
    Round 1: R0 bids T0 at 0 + (1.0 - 0.5) + 0.01 = 0.51, R1 bids T0 at 0 + (0.9 - 0.2) +
    0.01 = 0.71: R1 wins T0 at 0.71. Round 2: R0's utilities are (1.0 - 0.71, 0.5) =
    (0.29, 0.5); it bids T1 at 0 + (0.5 - 0.29) + 0.01 = 0.22 and wins. Stable."""
    res = run_auction(np.array([[1.0, 0.5], [0.9, 0.2]]), np.ones((2, 2), bool), 0.01)
    assert res.assignment.tolist() == [1, 0]
    assert res.bids.tolist() == [2, 1]
    assert res.rounds == 2
    np.testing.assert_allclose(res.price, [0.71, 0.22])


def test_negative_utility_stays_idle():
    """One task, values 1.0 and 0.8: R0 bids 1.0 + 0.01 (its alternative, idling, is worth 0)
    and wins; R1's best utility is then 0.8 - 1.01 < 0: it stays idle, no rebid."""
    res = run_auction(np.array([[1.0], [0.8]]), np.ones((2, 1), bool), 0.01)
    assert res.assignment.tolist() == [0, -1]
    assert res.bids.tolist() == [1, 1]
    np.testing.assert_allclose(res.price, [1.01])


def test_outbid_holder_rebids():
    """Values R0 = (1.0, 0.4), R1 = (0.9, 0.2), R2 = (0.95, 0.1), epsilon 0.01.
    Round 1: all bid T0: 0.61, 0.71, 0.86; R2 wins T0 at 0.86.
    Round 2: R0 has utilities (0.14, 0.4), bids T1 at 0.4 - 0.14 + 0.01 = 0.27; R1 has
    (0.04, 0.2), bids T1 at 0.17; R0 wins T1 at 0.27.
    Round 3: R1 has (0.04, -0.07): bids T0 at 0.86 + 0.04 - 0 + 0.01 = 0.91, displacing R2.
    Round 4: R2 has (0.04, -0.17): bids T0 at 0.96, displacing R1.
    R1 now has (-0.06, -0.07): negative, it stays idle. Bids 2, 3, 2; the total value 1.35 is
    the best possible."""
    values = np.array([[1.0, 0.4], [0.9, 0.2], [0.95, 0.1]])
    res = run_auction(values, np.ones((3, 2), bool), 0.01)
    assert res.assignment.tolist() == [1, -1, 0]
    assert res.bids.tolist() == [2, 3, 2]
    assert res.rounds == 4
    np.testing.assert_allclose(res.price, [0.96, 0.27])


def test_inverse_distance_values():
    """R0 at 1 m from T0 and 2 m from T1; R1 at 1 m from T1 and 3 m from T0: each takes its
    nearer task."""
    res = auction_assign([[0, 0], [3, 0]], [[-1, 0], [2, 0]], np.ones((2, 2), bool))
    assert res.assignment.tolist() == [0, 1]


def test_ineligible_pairs_are_never_bid():
    eligible = np.array([[False, True], [False, False]])
    res = auction_assign([[0, 0], [3, 0]], [[0, 0.5], [9, 9]], eligible)
    assert res.assignment.tolist() == [1, -1]
    assert res.bids.tolist() == [1, 0]


def test_allocator_messages_and_fresh_prices(kit):
    obs, infos, team = kit.board_point([[0, 0], [3, 0]], [[-1, 0], [2, 0]],
                                       events=[(1.0, "inspection", 1, 0)])
    alloc = AuctionAllocator()
    d = kit.decide(alloc, obs, infos, team)
    assert d.actions == {"corobot_0": 1, "corobot_1": 2}
    assert kit.message_counts(d) == {"PERFORMED": 1, "BID": int(alloc.last.bids.sum()),
                                  "ACCEPT": 2}
    first = alloc.last.price.copy()
    alloc.decide(obs, infos)  # a new auction starts from zero prices: same outcome
    np.testing.assert_array_equal(alloc.last.price, first)


def test_bad_parameters():
    with pytest.raises(ValueError):
        AuctionAllocator(epsilon=0)
    with pytest.raises(ValueError):
        run_auction(np.ones((1, 1)), np.ones((1, 1), bool), epsilon=-1)
