"""One CBBA robot's protocol on hand-built beliefs (no physics): when it claims, what it
commits, how it takes in inspections, claims and held tasks, and how often it speaks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta_env import BoardView, Message, Status
from policies import RobotView
from policies.cbba import CBBA, CBBARobot
from policies.cbba.bundle import COMMITTED, NOBODY
from policies.cbba.messages import encode

WINDOW = 0.5
TASKS = [[2.0, 0.0], [6.0, 0.0], [-5.0, 0.0]]
FAR = [[0.0, 0.0], [40.0, 40.0], [-40.0, 40.0]]  # robot 0 near the tasks, 1 and 2 far


def view(me=0, robot_xy=FAR, *, time=2.0, inbox=(), timer=False, remaining=(1, 2, 1),
         required=(1, 2, 1), status=None, task=None, assigned=None, inspected=None):
    rxy = np.asarray(robot_xy, float)
    txy = np.asarray(TASKS, float)
    m, n = len(rxy), len(txy)
    remaining = np.asarray(remaining, np.int64)
    status = np.full(m, Status.FREE) if status is None else np.asarray(status)
    task = np.full(m, -1) if task is None else np.asarray(task)
    assigned = np.full(n, -1) if assigned is None else np.asarray(assigned)
    inspected = np.zeros((m, n), bool) if inspected is None else np.asarray(inspected)
    board = BoardView(time=time, task_xy=txy, required=np.asarray(required),
                      remaining=remaining, on_board=remaining > 0, complete=remaining == 0,
                      assigned=assigned, inspected=inspected,
                      poses=np.column_stack([rxy, np.zeros(m)]), status=status, task=task,
                      events=(), more_arrivals=False)
    mask = (remaining > 0) & (assigned < 0) & ~inspected[me] & (status[me] == Status.FREE)
    return RobotView(agent=f"corobot_{me}", index=me, time=time, mask=mask, board=board,
                     inbox=tuple(inbox), timer=timer, bid_window=WINDOW)


def robot(index=0, m=3):
    return CBBARobot(index, m, np.random.default_rng(0), tasks=len(TASKS), speed=1.0)


def cbba(sender, winners, stamps, sent):
    y, z = np.zeros(len(TASKS) * 3), np.full(len(TASKS) * 3, NOBODY)
    for item, (who, bid) in winners.items():
        y[item], z[item] = bid, who
    (payload,) = encode(np.asarray(stamps, float), y, z, 3, len(TASKS))
    return Message("CBBA", sender, sent, payload, schema=CBBA)


def cbba_sent(act):
    return [p for kind, p, _ in act.messages if kind is CBBA]


def test_it_claims_its_first_task_once_the_item_has_settled_for_a_window():
    r = robot()
    first = r.act(view())
    assert first.claim == -1 and first.wake == pytest.approx(2.0 + WINDOW)
    head = r.bundle.path[0]
    assert head // 3 == 0  # task 0, 2 m away
    act = r.act(view(time=2.5, timer=True))
    assert act.claim == 0
    assert r.holding == head and r.y[head] == COMMITTED and r.z[head] == 0
    assert head not in r.bundle.items  # the path now starts where task 0 ends


def test_a_busy_robot_plans_from_the_end_of_its_task():
    """Task 1 becomes known while robot 0 drives to task 0 (2 m at 1 m/s, from t = 3 s; the
    other tasks unknown): it plans task 1 from there, 4 m on: done at 9 s."""
    unknown = {"remaining": (1, 0, 0), "required": (1, 0, 0)}
    r = robot()
    r.act(view(**unknown))
    r.act(view(time=2.5, timer=True, **unknown))  # claims task 0
    busy = {"status": [Status.ASSIGNED, Status.FREE, Status.FREE], "task": [0, -1, -1]}
    r.act(view(time=3.0, remaining=(1, 2, 0), required=(1, 2, 0), **busy))
    item = [it for it in r.bundle.items if it // 3 == 1]
    assert item and r.y[item[0]] == pytest.approx(1e5 - 9.0)


def test_its_message_rate_is_one_per_window_whatever_it_hears():
    r = robot()
    assert len(cbba_sent(r.act(view()))) == 1  # its first bids, at t = 2
    # news within the window that changes its belief: it waits for the window to end
    for k, t in enumerate((2.1, 2.2, 2.3)):
        news = cbba(1, {6: (1, 1e5 - 1.0 - k)}, [0, t, 0], t)
        act = r.act(view(time=t, inbox=[news]))
        assert cbba_sent(act) == [] and act.wake <= 2.5 + 1e-9
    assert len(cbba_sent(r.act(view(time=2.5, timer=True)))) == 1


def test_an_unchanged_belief_is_said_again_every_refresh_period():
    r = robot()
    r.act(view())
    r.act(view(time=2.5, timer=True))  # claims task 0, says so
    busy = {"status": [Status.ASSIGNED, Status.FREE, Status.FREE], "task": [0, -1, -1]}
    quiet = r.act(view(time=3.0, **busy))
    assert cbba_sent(quiet) == []
    due = r.last_sent + 4 * WINDOW
    assert quiet.wake == pytest.approx(due)
    assert len(cbba_sent(r.act(view(time=due, timer=True, **busy)))) == 1


def test_a_teammates_inspection_consumes_its_slot_and_frees_the_bundle_after_it():
    """Robot 1 won slot 0 of task 1 (robot 0 slot 1); robot 1 inspects task 1: its slot is
    consumed, robot 0's stays."""
    r = robot()
    r.act(view(inbox=[cbba(1, {3: (1, 1e5 - 0.5)}, [0, 2.0, 0], 2.0)]))
    mine = [it for it in r.bundle.items if it // 3 == 1]
    assert mine == [4]  # slot 1 of task 1: slot 0 is robot 1's
    inspected = np.zeros((3, 3), bool)
    inspected[1, 1] = True
    r.act(view(time=2.2, remaining=(1, 1, 1), inspected=inspected))
    assert r.done[3] and not r.done[4]
    assert r.z[3] == NOBODY and r.z[4] == 0


def test_a_task_complete_by_the_belief_consumes_every_slot():
    r = robot()
    r.act(view())
    inspected = np.zeros((3, 3), bool)
    inspected[2, 0] = True  # robot 2 did task 0, whoever the winner was
    r.act(view(time=2.2, remaining=(0, 2, 1), inspected=inspected))
    assert r.done[0] and r.z[0] == NOBODY
    assert all(it // 3 != 0 for it in r.bundle.items)


def test_a_task_a_teammate_holds_is_released_and_not_bid_for():
    r = robot()
    r.act(view())
    assert any(it // 3 == 0 for it in r.bundle.items)
    held = view(time=2.2, assigned=[1, -1, -1],
                status=[Status.FREE, Status.ASSIGNED, Status.FREE])
    act = r.act(held)
    assert all(it // 3 != 0 for it in r.bundle.items)
    assert act.claim != 0


def test_a_claim_that_ends_without_an_inspection_frees_the_item():
    r = robot()
    r.act(view())
    r.act(view(time=2.5, timer=True))  # claims task 0
    held = r.holding
    r.act(view(time=3.0, status=[Status.ASSIGNED, Status.FREE, Status.FREE],
               task=[0, -1, -1]))
    assert r.holding == held
    # free again and task 0 not inspected by it (refused: a teammate was there): the slot
    # is nobody's again, and it goes on with its next task at once (settled while it drove)
    act = r.act(view(time=4.0, assigned=[2, -1, -1],
                     status=[Status.FREE, Status.FREE, Status.ASSIGNED]))
    assert r.y[held] == 0.0 and r.z[held] == NOBODY
    assert act.claim == 1 and r.holding // 3 == 1


def test_out_of_play_it_is_silent():
    r = robot()
    act = r.act(view(status=[Status.FAILED, Status.FREE, Status.FREE]))
    assert act.messages == [] and act.claim == -1 and act.wake == math.inf


def test_a_claim_waits_a_window_after_its_bid_went_on_the_air():
    """Outbid on task 0 at t = 2.1, robot 0's new first item (task 1) is bid for in its next
    broadcast, at 2.5 (one a window): it claims at 3.0, not at 2.6."""
    r = robot()
    r.act(view())  # says its bids at t = 2 (task 0 first)
    news = cbba(1, {0: (1, 1e5 - 0.1)}, [0, 2.1, 0], 2.1)
    act = r.act(view(time=2.1, inbox=[news]))
    assert r.bundle.path[0] // 3 != 0 and cbba_sent(act) == []
    assert len(cbba_sent(r.act(view(time=2.5, timer=True)))) == 1
    assert r.act(view(time=2.6)).claim == -1
    head = r.bundle.path[0] // 3
    assert r.act(view(time=3.0, timer=True)).claim == head


def test_robots_bidding_at_once_spread_over_a_tasks_free_slots():
    """Robots 0 and 1 at the same spot, one task with two free slots: each bids its own slot
    (robot index modulo the open slots), so both can win in one round."""
    two = {"remaining": (2, 0, 0), "required": (2, 0, 0)}
    spot = [[0.0, 0.0], [0.0, 0.0], [40.0, 40.0]]
    r0, r1 = robot(0), robot(1)
    r0.act(view(0, spot, **two))
    r1.act(view(1, spot, **two))
    assert r0.bundle.items == [0] and r1.bundle.items == [1]
