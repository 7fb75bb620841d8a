"""The distributed protocols message by message, on hand-built views (no physics)."""

from __future__ import annotations

import math

import numpy as np

from mrta_env import BoardView, Message, Status
from mrta_env.sim.messages import ACCEPT
from policies import RobotView
from policies.auction import AuctionRobot
from policies.common.messages import BID, PLAN
from policies.greedy import GreedyRobot
from policies.hungarian import ScheduleRobot
from policies.hungarian_online import OnlineHungarianRobot
from policies.spatial_queue import SpatialQueueRobot

WINDOW = 0.5


def view(me, robot_xy, task_xy, *, time=1.0, inbox=(), timer=False, status=None,
         assigned=None, remaining=None, inspected=None, mask=None, required=None):
    """Robot ``me``'s view: every robot believed free, every task open, unless told."""
    rxy = np.asarray(robot_xy, float).reshape(-1, 2)
    txy = np.asarray(task_xy, float).reshape(-1, 2)
    m, n = len(rxy), len(txy)
    status = np.full(m, Status.FREE) if status is None else np.asarray(status)
    assigned = np.full(n, -1) if assigned is None else np.asarray(assigned)
    remaining = np.ones(n, np.int64) if remaining is None else np.asarray(remaining)
    inspected = np.zeros((m, n), bool) if inspected is None else np.asarray(inspected)
    required = remaining.copy() if required is None else np.asarray(required)
    board = BoardView(time=time, task_xy=txy, required=required, remaining=remaining,
                      on_board=remaining > 0, complete=remaining == 0, assigned=assigned,
                      inspected=inspected, poses=np.column_stack([rxy, np.zeros(m)]),
                      status=status, task=np.full(m, -1), events=(), more_arrivals=False)
    if mask is None:
        mask = (remaining > 0) & (assigned < 0) & ~inspected[me] & (status[me] == Status.FREE)
    return RobotView(agent=f"corobot_{me}", index=me, time=time, mask=np.asarray(mask, bool),
                     board=board, inbox=tuple(inbox), timer=timer, bid_window=WINDOW)


def bid(sender, task, value, time=1.0, seq=1):
    return Message("BID", sender, time, (task, value), seq, schema=BID)


ROBOTS = [[0.0, 0.0], [4.0, 0.0]]
TASKS = [[1.0, 0.0], [3.0, 0.0]]  # task 0 is 1 m from robot 0, 3 m from robot 1


def rng():
    return np.random.default_rng(0)


def test_greedy_bids_its_nearest_task_with_a_window():
    act = GreedyRobot(0, 2, rng()).act(view(0, ROBOTS, TASKS, timer=True))
    assert act.claim == -1
    assert act.messages == [(BID, (0, 1.0), 1)]
    assert act.wake == 1.0 + WINDOW


def test_greedy_lowest_bid_wins_as_soon_as_everyone_has_bid():
    robot = GreedyRobot(0, 2, rng())
    robot.act(view(0, ROBOTS, TASKS, timer=True))  # bids task 0 at 1 m
    act = robot.act(view(0, ROBOTS, TASKS, inbox=[bid(1, 0, 3.0)]))  # robot 1: task 0 at 3 m
    assert act.claim == 0 and act.wake == math.inf


def test_greedy_loser_rebids_the_next_task_in_the_same_round():
    robot = GreedyRobot(1, 2, rng())
    first = robot.act(view(1, ROBOTS, TASKS, timer=True))  # robot 1's nearest: task 1 at 1 m
    assert first.messages == [(BID, (1, 1.0), 1)]
    # robot 0 bids task 1 at 0.5 m (it moved): robot 1 lost task 1 and re-bids task 0
    act = robot.act(view(1, [[3.5, 0.0], [4.0, 0.0]], TASKS, inbox=[bid(0, 1, 0.5)]))
    assert act.claim == -1
    assert act.messages == [(BID, (0, 3.0), 1)]  # same round number: a re-bid


def test_greedy_acts_on_what_it_has_when_the_window_closes():
    """A lost BID: robot 1's bid never came; when the window closes robot 0 claims on its
    own bid alone."""
    robot = GreedyRobot(0, 2, rng())
    robot.act(view(0, ROBOTS, TASKS, timer=True))
    assert robot.act(view(0, ROBOTS, TASKS, time=1.2)).claim == -1  # still waiting
    assert robot.act(view(0, ROBOTS, TASKS, time=1.5, timer=True)).claim == 0


def test_greedy_rebids_when_an_accept_takes_its_task():
    robot = GreedyRobot(0, 2, rng())
    robot.act(view(0, ROBOTS, TASKS, timer=True))  # bid for task 0
    accept = Message("ACCEPT", 1, 1.1, (0,), schema=ACCEPT)
    # its belief now has task 0 held by robot 1 (and robot 1 busy)
    act = robot.act(view(0, ROBOTS, TASKS, time=1.1, inbox=[accept], assigned=[1, -1],
                         status=[Status.FREE, Status.ASSIGNED]))
    assert act.claim == 1  # nobody else is free: it re-bids task 1 and wins at once
    assert act.messages[0] == (BID, (1, 3.0), 1)


def test_greedy_without_an_open_task_passes_once():
    robot = GreedyRobot(0, 2, rng())
    none = np.zeros(2, bool)
    act = robot.act(view(0, ROBOTS, TASKS, inbox=[bid(1, 1, 1.0)], mask=none))
    assert act.messages == [(BID, (2, 0.0), 0)]  # task id n = 2: a pass
    assert robot.act(view(0, ROBOTS, TASKS, inbox=[bid(1, 0, 3.0)], mask=none)).messages == []


def test_a_robot_that_passed_waits_for_news_instead_of_passing_again():
    # robot 1 is nearer task 0 (the only one): robot 0 loses, has nothing left and passes;
    # teammates' passes of the same instant must not start another round (they once did,
    # for ever, without the clock moving)
    three = [[0.0, 0.0], [4.0, 0.0], [9.0, 0.0]]
    robot = GreedyRobot(0, 3, rng())
    robot.act(view(0, three, [[3.0, 0.0]], timer=True))
    lost = robot.act(view(0, three, [[3.0, 0.0]], inbox=[bid(1, 0, 1.0), bid(2, 1, 0.0)]))
    assert [payload[0] for _, payload, _ in lost.messages] == [1]  # a pass (task id n)
    again = robot.act(view(0, three, [[3.0, 0.0]], inbox=[bid(2, 1, 0.0)]))
    assert again.messages == [] and again.claim == -1
    # its window closed and, by its belief, nobody took task 0 after all: it bids again
    news = robot.act(view(0, three, [[3.0, 0.0]], time=1.6, timer=True))
    assert [payload[0] for _, payload, _ in news.messages] == [0]


def test_a_pass_counts_as_heard():
    robot = GreedyRobot(0, 2, rng())
    robot.act(view(0, ROBOTS, TASKS, timer=True))
    assert robot.act(view(0, ROBOTS, TASKS, inbox=[bid(1, 2, 0.0)])).claim == 0


def test_spatial_queue_bids_its_highest_score():
    # robot 0 between three tasks: the queue head is the task with most look-ahead
    tasks = [[1.0, 0.0], [-1.0, 0.0], [-1.0, 1.0]]
    act = SpatialQueueRobot(0, 1, rng()).act(view(0, [[0.0, 0.0]], tasks, timer=True))
    (_, (task, value), _), = act.messages
    assert task in (1, 2) and value > 1.0  # the pair of near tasks beats the lone one
    assert act.claim == task  # alone: it decides at once


def test_auction_outbid_robot_rebids_at_the_new_price():
    robot = AuctionRobot(1, 2, rng(), epsilon=1e-3)
    first = robot.act(view(1, ROBOTS, [[3.0, 0.0], [7.0, 0.0]], timer=True))
    (_, (task, price), _), = first.messages
    assert task == 0  # 1 m away: worth 1, second best worth 1/3: bid 2/3 + eps
    assert math.isclose(price, 1.0 - 1.0 / 3.0 + 1e-3)
    # robot 0 bids more for task 0: robot 1 is outbid and bids for task 1 instead
    act = robot.act(view(1, ROBOTS, [[3.0, 0.0], [7.0, 0.0]], inbox=[bid(0, 0, 0.9)]))
    (_, (task, _), _), = act.messages
    assert task == 1 and act.claim == -1


def test_auction_owner_claims_once_everyone_owns_or_passes():
    robot = AuctionRobot(0, 2, rng())
    robot.act(view(0, ROBOTS, TASKS, timer=True))  # bids for task 0
    act = robot.act(view(0, ROBOTS, TASKS, inbox=[bid(1, 1, 0.5)]))  # robot 1 owns task 1
    assert act.claim == 0


def test_auction_forgets_a_price_that_no_live_bid_backs():
    # robot 0 is outbid for the only task (price 5: it passes), then misses robot 1's ACCEPT;
    # once that bid is older than two windows the price is gone and robot 0 bids again
    one = [[1.0, 0.0]]
    robot = AuctionRobot(0, 2, rng())
    robot.act(view(0, ROBOTS, one, timer=True))
    passed = robot.act(view(0, ROBOTS, one, time=1.1, inbox=[bid(1, 0, 5.0, time=1.1)]))
    assert [payload[0] for _, payload, _ in passed.messages] == [1]  # a pass (task id n)
    later = robot.act(view(0, ROBOTS, one, time=9.0, timer=True))
    assert 0 not in robot.price
    assert [payload[0] for _, payload, _ in later.messages] == [0]


def test_auction_owner_repeats_its_bid_then_claims_after_its_patience():
    # robot 0 owns task 0, but robot 1 (outbid for it, believed free) never re-bids: its
    # re-bid is lost. Robot 0 repeats its bid every window and claims after PATIENCE windows.
    from policies.common.rounds import PATIENCE

    robot = AuctionRobot(0, 2, rng())
    robot.act(view(0, ROBOTS, TASKS, timer=True))  # bids 1.0 + eps for task 0
    first = robot.act(view(0, ROBOTS, TASKS, time=1.0, inbox=[bid(1, 0, 0.5)]))
    assert first.messages == [] and first.wake == 1.0 + WINDOW  # mail: wait for the window
    assert robot.act(view(0, ROBOTS, TASKS, time=1.0, inbox=[bid(1, 0, 0.5)])).messages == []
    t = 1.0 + WINDOW
    act = robot.act(view(0, ROBOTS, TASKS, time=t, timer=True))
    repeats = 0
    while act.claim < 0:
        assert [k for k, _, _ in act.messages] == [BID] and act.messages[0][1][0] == 0
        repeats += 1
        t += WINDOW
        act = robot.act(view(0, ROBOTS, TASKS, time=t, timer=True))
        assert repeats <= PATIENCE + 1
    assert act.claim == 0 and repeats >= PATIENCE - 1


def test_online_hungarian_leader_plans_for_the_bidders():
    leader = OnlineHungarianRobot(0, 2, rng())
    first = leader.act(view(0, ROBOTS, TASKS, timer=True))
    assert [m[0] for m in first.messages] == [BID] and first.claim == -1
    act = leader.act(view(0, ROBOTS, TASKS, inbox=[bid(1, 1, 1.0)]))
    assert act.claim == 0
    assert act.messages == [(PLAN, (1, (1,)), 1)]


def test_online_hungarian_follower_claims_its_plan_and_rebids_without_one():
    follower = OnlineHungarianRobot(1, 2, rng())
    follower.act(view(1, ROBOTS, TASKS, timer=True))
    plan = Message("PLAN", 0, 1.0, (1, (1,)), 1, schema=PLAN)
    assert follower.act(view(1, ROBOTS, TASKS, inbox=[bid(0, 0, 1.0), plan])).claim == 1
    lonely = OnlineHungarianRobot(1, 2, rng())
    lonely.act(view(1, ROBOTS, TASKS, timer=True))
    lonely.act(view(1, ROBOTS, TASKS, inbox=[bid(0, 0, 1.0)]))  # robot 0 leads ...
    again = lonely.act(view(1, ROBOTS, TASKS, time=1.5, timer=True))  # ... its PLAN was lost
    assert again.messages and again.messages[0][0] is BID


def test_schedule_master_broadcasts_plans_and_robots_follow_them():
    master = ScheduleRobot(0, 2, rng(), speed=1.0)
    assert master.act(view(0, ROBOTS, TASKS, time=0.0)).messages == []  # the start-up
    act = master.act(view(0, ROBOTS, TASKS, time=1.0, timer=True))  # the start-up ended
    plans = {m[1][0]: m[1][1] for m in act.messages if m[0] is PLAN}
    assert set(plans) == {1} and plans[1] == (1,)
    other = ScheduleRobot(1, 2, rng(), speed=1.0)
    msg = Message("PLAN", 0, 0.0, (1, plans[1]), act.messages[0][2], schema=PLAN)
    assert other.act(view(1, ROBOTS, TASKS, time=1.0, inbox=[msg], timer=True)).claim == 1
    done = view(1, ROBOTS, TASKS, time=5.0, inspected=[[False, False], [False, True]],
                remaining=[1, 0], required=[1, 1])
    # its schedule is done, but task 0 is open and it has not inspected it: a re-plan (a
    # teammate lost) may still need it, so it stays until the task is done
    assert not other.act(done).retire
    done = view(1, ROBOTS, TASKS, time=6.0, inspected=[[True, False], [False, True]],
                remaining=[0, 0], required=[1, 1])
    assert other.act(done).retire


def test_schedule_master_replans_around_a_lost_teammate():
    master = ScheduleRobot(0, 2, rng(), speed=1.0)
    master.act(view(0, ROBOTS, TASKS, time=1.0, timer=True))
    lost = view(0, ROBOTS, TASKS, time=9.0, status=[Status.ASSIGNED, Status.RETIRED])
    act = master.act(lost)
    assert master.plans[0] == (0, 1) or set(master.plans[0]) == {0, 1}
    assert not any(m[1][0] == 1 for m in act.messages)  # no plan sent to the lost robot
