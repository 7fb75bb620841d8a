"""CBBA's consensus (Choi, Brunet and How 2009, Table 1) on hand-built messages: one case per
row of the table (both outcomes where a row has a condition), the timestamp merge, and
message sequences through a robot's own protocol."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_env import BoardView, Message, Status
from policies import RobotView
from policies.cbba import CBBA, CBBARobot
from policies.cbba.bundle import NOBODY
from policies.cbba.consensus import LEAVE, RESET, SCALAR, UPDATE, apply, rule, rules
from policies.cbba.messages import decode, encode

RI, RK, RM, RN = 0, 1, 2, 3  # receiver i, sender k, third robots m and n
NONE = NOBODY
OLD, NEW = 1.0, 2.0  # timestamps: older and newer news
HI, LO = 9.0, 4.0  # bids


def stamps(**newer):
    """(s_k, s_i) over robots i, k, m, n: the sender's news of each robot named in
    ``newer`` is NEW (else as old as the receiver's); ``newer[name] = "receiver"`` makes the
    receiver's newer instead."""
    sk = np.full(4, OLD)
    si = np.full(4, OLD)
    for name, who in newer.items():
        idx = {"m": RM, "n": RN}[name]
        if who == "receiver":
            si[idx] = NEW
        else:
            sk[idx] = NEW
    return sk, si


# (row, sender's z_kj, y_kj, receiver's z_ij, y_ij, timestamps, expected action)
CASES = [
    (1, RK, HI, RI, LO, {}, UPDATE),
    (1, RK, LO, RI, HI, {}, LEAVE),
    (2, RK, LO, RK, HI, {}, UPDATE),
    (3, RK, LO, RM, HI, {"m": "sender"}, UPDATE),  # newer news of m
    (3, RK, HI, RM, LO, {}, UPDATE),  # a better bid
    (3, RK, LO, RM, HI, {}, LEAVE),
    (4, RK, LO, NONE, 0.0, {}, UPDATE),
    (5, RI, HI, RI, HI, {}, LEAVE),
    (6, RI, HI, RK, LO, {}, RESET),
    (7, RI, HI, RM, LO, {"m": "sender"}, RESET),
    (7, RI, HI, RM, LO, {}, LEAVE),
    (8, RI, HI, NONE, 0.0, {}, LEAVE),
    (9, RM, HI, RI, LO, {"m": "sender"}, UPDATE),
    (9, RM, LO, RI, HI, {"m": "sender"}, LEAVE),  # newer, but not better
    (9, RM, HI, RI, LO, {}, LEAVE),  # better, but not newer
    (10, RM, LO, RK, HI, {"m": "sender"}, UPDATE),
    (10, RM, LO, RK, HI, {}, RESET),
    (11, RM, LO, RM, HI, {"m": "sender"}, UPDATE),
    (11, RM, HI, RM, LO, {}, LEAVE),
    (12, RM, LO, RN, HI, {"m": "sender", "n": "sender"}, UPDATE),  # newer of both
    (12, RM, HI, RN, LO, {"m": "sender"}, UPDATE),  # newer of m, and better
    (12, RM, LO, RN, HI, {"m": "receiver", "n": "sender"}, RESET),  # n moved on, m is stale
    (12, RM, LO, RN, HI, {"m": "sender"}, LEAVE),  # newer of m, not better, n not newer
    (12, RM, HI, RN, LO, {}, LEAVE),
    (13, RM, LO, NONE, 0.0, {"m": "sender"}, UPDATE),
    (13, RM, LO, NONE, 0.0, {}, LEAVE),
    (14, NONE, 0.0, RI, HI, {}, LEAVE),
    (15, NONE, 0.0, RK, HI, {}, UPDATE),
    (16, NONE, 0.0, RM, HI, {"m": "sender"}, UPDATE),
    (16, NONE, 0.0, RM, HI, {}, LEAVE),
    (17, NONE, 0.0, NONE, 0.0, {}, LEAVE),
]
IDS = [f"row{c[0]:02d}-{['leave', 'update', 'reset'][c[-1]]}-{k}" for k, c in enumerate(CASES)]


@pytest.mark.parametrize(("row", "zk", "yk", "zi", "yi", "newer", "expected"), CASES, ids=IDS)
def test_table_row(row, zk, yk, zi, yi, newer, expected):
    sk, si = stamps(**newer)
    got_row, action = rules(RI, RK, np.array([yk]), np.array([zk]), np.array([yi]),
                            np.array([zi]), sk, si)
    assert int(got_row[0]) == row
    assert int(action[0]) == expected
    assert rule(RI, RK, yk, zk, yi, zi, sk, si) == (row, expected)  # the one-item form
    # and what it does to the receiver's belief
    y, z, s = np.array([yi]), np.array([zi]), si.copy()
    out = apply(RI, RK, np.array([0]), np.array([yk]), np.array([zk]), sk, y, z, s, now=5.0)
    want = {UPDATE: (yk, zk), RESET: (0.0, NONE), LEAVE: (yi, zi)}[expected]
    assert (float(y[0]), int(z[0])) == want
    assert out.changed == (want != (yi, zi))


def test_the_one_item_and_the_vectorised_rules_agree():
    """On random beliefs of 5 robots (ties in bids and timestamps included), item by item;
    and apply() gives the same belief whichever form it takes (few or many items)."""
    rng = np.random.default_rng(0)
    size = 400
    for receiver, sender in ((0, 1), (3, 2)):
        yk, yi = rng.choice([0.0, 3.0, 5.0, 7.0], size), rng.choice([0.0, 3.0, 5.0, 7.0], size)
        zk, zi = rng.integers(-1, 5, size), rng.integers(-1, 5, size)
        yk[zk < 0], yi[zi < 0] = 0.0, 0.0
        sk, si = rng.choice([1.0, 2.0], 5), rng.choice([1.0, 2.0], 5)
        rows, acts = rules(receiver, sender, yk, zk, yi, zi, sk, si)
        for j in range(size):
            assert rule(receiver, sender, yk[j], int(zk[j]), yi[j], int(zi[j]), sk, si) == (
                rows[j], acts[j]), j
        assert set(rows.tolist()) == set(range(1, 18))
        many = (yi.copy(), zi.copy(), si.copy())
        apply(receiver, sender, np.arange(size), yk, zk, sk, *many, now=3.0)
        few = (yi.copy(), zi.copy(), si.copy())
        for start in range(0, size, SCALAR // 2):  # the same items a few at a time
            part = np.arange(start, min(start + SCALAR // 2, size))
            apply(receiver, sender, part, yk[part], zk[part], sk, few[0], few[1],
                  si.copy(), now=3.0)
        assert np.array_equal(many[0], few[0]) and np.array_equal(many[1], few[1])


def test_every_row_is_covered():
    assert {c[0] for c in CASES} == set(range(1, 18))


def test_equal_bids_go_to_the_lower_index():
    # row 1: sender k = 1 bids what receiver i = 0 bids: i keeps it; row 9 with m = 2
    # against i = 3: m is lower and wins
    sk, si = stamps(m="sender")
    _, action = rules(0, 1, np.array([HI]), np.array([1]), np.array([HI]), np.array([0]),
                      sk, si)
    assert action[0] == LEAVE
    _, action = rules(3, 1, np.array([HI]), np.array([2]), np.array([HI]), np.array([3]),
                      sk, si)
    assert action[0] == UPDATE


def test_timestamps_merge_after_the_rules():
    """The rules compare the receiver's timestamps from before the message; afterwards
    ``s_ik`` is the time of receipt and the rest are the newer of both."""
    s = np.array([0.0, 1.0, 3.0, 0.5])
    sk = np.array([2.0, 0.0, 1.0, 4.0])
    y, z = np.array([LO]), np.array([RM])
    # row 11: the sender's news of m (1.0) is older than the receiver's (3.0): leave
    apply(RI, RK, np.array([0]), np.array([HI]), np.array([RM]), sk, y, z, s, now=7.0)
    assert (y[0], z[0]) == (LO, RM)
    assert s.tolist() == [0.0, 7.0, 3.0, 4.0]  # own entry kept; k at receipt; max for n


# ------------------------------------------------------------------ message sequences
WINDOW = 0.5
TASKS = [[2.0, 0.0], [6.0, 0.0]]


def view(me, robot_xy, *, time=2.0, inbox=(), remaining=(1, 1), status=None, assigned=None,
         inspected=None):
    """Robot ``me``'s belief: every task known, every robot free, unless told."""
    rxy = np.asarray(robot_xy, float)
    txy = np.asarray(TASKS, float)
    m, n = len(rxy), len(txy)
    remaining = np.asarray(remaining, np.int64)
    status = np.full(m, Status.FREE) if status is None else np.asarray(status)
    assigned = np.full(n, -1) if assigned is None else np.asarray(assigned)
    inspected = np.zeros((m, n), bool) if inspected is None else np.asarray(inspected)
    board = BoardView(time=time, task_xy=txy, required=remaining.copy(), remaining=remaining,
                      on_board=remaining > 0, complete=remaining == 0, assigned=assigned,
                      inspected=inspected, poses=np.column_stack([rxy, np.zeros(m)]),
                      status=status, task=np.full(m, -1), events=(), more_arrivals=False)
    mask = (remaining > 0) & (assigned < 0) & ~inspected[me] & (status[me] == Status.FREE)
    return RobotView(agent=f"corobot_{me}", index=me, time=time, mask=mask, board=board,
                     inbox=tuple(inbox), timer=False, bid_window=WINDOW)


def robot(index, m=3):
    return CBBARobot(index, m, np.random.default_rng(0), tasks=len(TASKS), speed=1.0)


def cbba_message(sender, m, winners, stamps_, sent=2.0):
    """A one-part CBBA message from ``sender`` believing ``winners`` {item: (robot, bid)}."""
    y, z = np.zeros(len(TASKS) * m), np.full(len(TASKS) * m, NOBODY)
    for item, (who, bid) in winners.items():
        y[item], z[item] = bid, who
    (payload,) = encode(np.asarray(stamps_, float), y, z, m, len(TASKS))
    return Message("CBBA", sender, sent, payload, schema=CBBA)


def sent_beliefs(act, m):
    """{item: (winner, bid)} of the CBBA parts a robot broadcast."""
    out = {}
    for kind, payload, _ in act.messages:
        assert kind is CBBA
        part = decode(CBBA.check("test", payload), m)
        out.update({int(i): (int(w), float(b))
                    for i, w, b in zip(part.items, part.winners, part.bids)})
    return out


def test_a_robot_bids_its_nearest_task_first_and_says_so():
    r0 = robot(0)
    act = r0.act(view(0, [[0.0, 0.0], [8.0, 0.0], [20.0, 0.0]]))
    said = sent_beliefs(act, 3)
    # task 0 is 2 m away (done at t = 4 s), task 1 after it (done at 8 s): both in the
    # bundle, task 0's slot 0 (item 0) and task 1's slot 0 (item 3)
    assert r0.bundle.path == [0, 3]
    assert said == {0: (0, pytest.approx(1e5 - 4.0)), 3: (0, pytest.approx(1e5 - 8.0))}


def test_an_outbid_robot_releases_that_item_and_the_ones_after_it():
    """Row 1 in a sequence: robot 0 holds task 0 then task 1 in its bundle; robot 1 says it
    wins task 0 with a higher bid: robot 0 updates, releases task 0 and task 1 (added after
    it), and rebuilds without task 0."""
    r0 = robot(0)
    r0.act(view(0, [[0.0, 0.0], [8.0, 0.0], [20.0, 0.0]]))
    assert r0.bundle.items == [0, 3]
    msg = cbba_message(1, 3, {0: (1, 1e5 - 1.0)}, [0.0, 2.5, 0.0], sent=2.5)
    act = r0.act(view(0, [[0.0, 0.0], [8.0, 0.0], [20.0, 0.0]], time=2.5, inbox=[msg]))
    assert r0.z[0] == 1 and r0.y[0] == pytest.approx(1e5 - 1.0)
    assert r0.bundle.items == [3]  # task 1 alone now, from where it stands (6 m: 8.5 s)
    assert r0.y[3] == pytest.approx(1e5 - 8.5)
    assert act.claim == -1  # its new first item has not settled yet


def test_a_sender_that_dropped_its_bid_resets_the_receivers_copy():
    """Row 15: robot 2 believes robot 1 wins item 3; robot 1's next message lists nothing
    for task 1 (nobody wins it): robot 2 updates to no winner."""
    r2 = robot(2)
    far = [[0.0, 0.0], [8.0, 0.0], [50.0, 50.0]]
    r2.act(view(2, far, inbox=[cbba_message(1, 3, {3: (1, 1e5 - 3.0)}, [0, 2, 0])]))
    assert r2.z[3] == 1
    r2.act(view(2, far, time=3.0, inbox=[cbba_message(1, 3, {}, [0, 3, 0], sent=3.0)]))
    assert r2.z[3] != 1  # reset by the sender's own news (and maybe re-won by robot 2)


def test_relayed_news_of_a_third_robot_needs_a_newer_timestamp():
    """Rows 11 and 16 in a sequence: robot 0 heard robot 2 bid item 0 at t = 2; robot 1
    relays that nobody wins it, with news of robot 2 from t = 1 (older): robot 0 keeps
    robot 2's bid; relayed again with news from t = 3 (newer): it updates."""
    r0 = robot(0)
    far = [[50.0, 50.0], [60.0, 60.0], [2.0, 1.0]]
    r0.act(view(0, far, inbox=[cbba_message(2, 3, {0: (2, 1e5 - 1.0)}, [0, 0, 2.0])]))
    assert r0.z[0] == 2
    stale = cbba_message(1, 3, {}, [0.0, 2.5, 1.0], sent=2.5)
    r0.act(view(0, far, time=2.5, inbox=[stale]))
    assert r0.z[0] == 2
    fresh = cbba_message(1, 3, {}, [0.0, 3.0, 3.0], sent=3.0)
    r0.act(view(0, far, time=3.0, inbox=[fresh]))
    assert r0.z[0] != 2


def test_a_robot_believed_lost_has_its_bids_reset():
    r0 = robot(0)
    far = [[50.0, 50.0], [2.0, 0.0], [60.0, 60.0]]
    r0.act(view(0, far, inbox=[cbba_message(1, 3, {0: (1, 1e5 - 1.0)}, [0, 2, 0])]))
    assert r0.z[0] == 1
    lost = [Status.FREE, Status.RETIRED, Status.FREE]  # robot 1 silent past the timeout
    r0.act(view(0, far, time=9.0, status=lost))
    assert r0.z[0] != 1
    # and news naming it as a winner, relayed by robot 2, is not taken in
    r0.act(view(0, far, time=9.5, status=lost,
                inbox=[cbba_message(2, 3, {3: (1, 1e5 - 2.0)}, [0, 9.0, 9.5], sent=9.5)]))
    assert r0.z[3] != 1
