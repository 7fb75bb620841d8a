"""One distributed-planner robot on hand-built beliefs (no physics): it plans and claims only
what its belief holds, announces before it claims, yields to a nearer announcer, follows a
teammate's team plan, and its options and messages are checked."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta_env import BoardView, Message, Status
from policies import RobotView, TeamSpec, make_allocator
from policies.common.messages import BID
from policies.dplan import INSPECTED, TEAMPLAN, DistributedPlanner
from policies.dplan.messages import decode, encode, inspected
from policies.dplan.robot import Intent, PlannerRobot, planning_board, with_reports

WINDOW = 0.5
# task 1 lies right beside robot 0; tasks 0 and 2 farther off
TASKS = [[6.0, 0.0], [0.5, 0.0], [-6.0, 0.0]]
ROBOTS = [[0.0, 0.0], [8.0, 8.0], [-8.0, 8.0]]


def view(me=0, *, known=(True, True, True), time=2.0, inbox=(), timer=False,
         remaining=(1, 2, 1), status=None, task=None, assigned=None, inspected=None):
    rxy = np.asarray(ROBOTS, float)
    m, n = len(rxy), len(TASKS)
    known = np.asarray(known, bool)
    remaining = np.where(known, np.asarray(remaining, np.int64), 0)
    txy = np.where(known[:, None], np.asarray(TASKS, float), 0.0)  # unknown: zeros
    status = np.full(m, Status.FREE) if status is None else np.asarray(status)
    task = np.full(m, -1) if task is None else np.asarray(task)
    assigned = np.full(n, -1) if assigned is None else np.asarray(assigned)
    inspected = np.zeros((m, n), bool) if inspected is None else np.asarray(inspected, bool)
    board = BoardView(time=time, task_xy=txy, required=np.where(known, 2, 0),
                      remaining=remaining, on_board=remaining > 0,
                      complete=np.zeros(n, bool), assigned=assigned, inspected=inspected,
                      poses=np.column_stack([rxy, np.zeros(m)]), status=status, task=task,
                      events=(), more_arrivals=False)
    mask = (remaining > 0) & (assigned < 0) & (status[me] == Status.FREE) & ~inspected[me]
    return RobotView(agent=f"corobot_{me}", index=me, time=time, mask=mask, board=board,
                     inbox=tuple(inbox), timer=timer, bid_window=WINDOW)


TEAM = TeamSpec(agents=("corobot_0", "corobot_1", "corobot_2"), max_tasks=len(TASKS),
                speed=0.5, coordination="distributed", bid_window=WINDOW)


def robot(index=0, **options):
    return PlannerRobot(index, TEAM, DistributedPlanner(**options), np.random.default_rng(0))


def bids(act):
    return [p for kind, p, _ in act.messages if kind is BID]


def run(r, views):
    """Step ``r`` through ``views`` (callables of the time) until it claims; the claims."""
    claims = []
    for v in views:
        act = r.step(v)
        if act.claim >= 0:
            claims.append(act.claim)
    return claims


def test_a_task_missing_from_its_belief_is_never_planned_bid_or_claimed():
    # truth: task 1 lies 0.5 m from robot 0, the obvious first claim; its belief never
    # received task 1's TASK announcement
    r = robot()
    seen = []
    for k in range(12):
        act = r.step(view(known=(True, False, True), time=2.0 + 0.1 * k, timer=True))
        seen += [int(p[0]) for p in bids(act)]
        if act.claim >= 0:
            seen.append(act.claim)
        plan = r.planner.plan
        assert plan is not None and all(1 not in lst for lst in plan)
    assert seen and 1 not in seen
    # the same robot, told of task 1, goes there first: the hiding is what kept it away
    told = robot()
    act = told.step(view(time=2.0, timer=True))
    assert [int(p[0]) for p in bids(act)] == [1]


def test_it_announces_its_next_claim_and_claims_after_settling():
    r = robot()
    first = r.step(view(time=2.0))
    assert first.claim < 0 and [int(p[0]) for p in bids(first)] == [1]
    assert first.wake == pytest.approx(2.0 + r.settle * WINDOW)
    later = r.step(view(time=2.0 + r.settle * WINDOW, timer=True))
    assert later.claim == 1
    assert [kind for kind, _, _ in later.messages] == [TEAMPLAN]  # the plan it acted on
    (payload,) = [p for kind, p, _ in later.messages if kind is TEAMPLAN]
    lists = decode(payload, 3, len(TASKS))
    assert sorted(lists) == [0, 1, 2] and lists[0][:1] == [1]  # the plan it claimed from


def test_a_nearer_announcer_keeps_the_task():
    r = robot()
    r.step(view(time=2.0))  # robot 0 bids for task 1 at 0.5 m
    near = Message("BID", 1, 2.05, (1, 0.1), schema=BID)  # robot 1 says 0.1 m
    act = r.step(view(time=2.1, timer=True, inbox=(near,)))
    assert act.claim != 1 and r.yielded == 1
    assert all(int(p[0]) != 1 for p in bids(act))


def test_a_farther_announcer_does_not():
    r = robot()
    r.step(view(time=2.0))
    far = Message("BID", 1, 2.05, (1, 9.0), schema=BID)
    assert r.step(view(time=2.1, timer=True, inbox=(far,))).claim == 1


def test_the_planning_board_takes_the_lowest_announcements_as_claims():
    b = view().board
    intents = {1: Intent(0, 3.0, 1.9), 2: Intent(0, 2.0, 1.9)}
    out = planning_board(b, 0, intents, None)
    assert out.assigned.tolist() == [2, -1, -1] and int(out.status[2]) == Status.ASSIGNED
    assert int(out.status[1]) == Status.FREE
    # my own lower standing announcement keeps the task open in my planning board
    mine = planning_board(b, 0, intents, Intent(0, 1.0, 1.9))
    assert mine.assigned.tolist() == [-1, -1, -1]
    # an announcement for a task unknown to the belief is ignored
    hidden = view(known=(False, True, True)).board
    assert planning_board(hidden, 0, {1: Intent(0, 1.0, 1.9)}, None).assigned[0] == -1


def test_it_follows_a_teammates_team_plan_without_planning():
    r = robot()
    r.step(view(time=2.0, status=[Status.FREE, Status.ASSIGNED, Status.ASSIGNED],
                task=[-1, 0, 2], assigned=[1, -1, 2]))
    plans = r.plans
    (payload,) = encode([[1], [], []])
    msg = Message("TEAMPLAN", 1, 2.05, payload, schema=TEAMPLAN)
    act = r.step(view(time=2.1, inbox=(msg,), status=[Status.FREE, Status.ASSIGNED,
                                                       Status.ASSIGNED],
                      task=[-1, 0, 2], assigned=[1, -1, 2]))
    assert r.adopted == 1 and r.plans == plans
    assert act.claim == 1 or [int(p[0]) for p in bids(act)] == [1]


def test_a_busy_or_failed_robot_says_nothing():
    r = robot()
    busy = r.step(view(status=[Status.ASSIGNED, Status.FREE, Status.FREE], task=[1, -1, -1],
                       assigned=[-1, 0, -1]))
    assert busy.claim < 0 and not busy.messages and busy.wake == math.inf
    failed = r.step(view(status=[Status.FAILED, Status.FREE, Status.FREE]))
    assert failed.claim < 0 and not failed.messages


def test_the_work_budget_caps_each_plan():
    # the annealing stops at the work cap (counted units), at most one evaluation past it
    r = robot(robot_plan_iterations=100_000, robot_work=2_000)
    r.step(view(time=2.0))
    last = r.planner.work_last
    assert 2_000 <= last.units <= 2_000 + 10 and last.steps < 100_000
    free = robot(robot_plan_iterations=2_000, robot_work=0)
    free.step(view(time=2.0))
    assert free.planner.work_last.steps == 2_000


def test_team_plans_round_trip_in_parts():
    lists = [[j % 40 for j in range(r, r + 30)] for r in range(12)]
    parts = encode(lists)
    assert len(parts) > 1 and all(len(p[2]) <= 255 for p in parts)
    got: dict[int, list[int]] = {}
    for p in parts:
        TEAMPLAN.check("test", p)  # the declared schema takes it
        got.update(decode(p, 12, 40))
    assert [got[r] for r in range(12)] == lists
    with pytest.raises(ValueError, match="TEAMPLAN"):
        decode((0, 2, (1, 3)), 2, 40)
    with pytest.raises(ValueError, match="task >= 4"):
        decode((0, 1, (1, 7)), 1, 4)


@pytest.mark.parametrize("option, value", [("robot_iterations", -1), ("robot_work", 1.5),
                                           ("settle", -0.1), ("patience", 0),
                                           ("shared_draws", "yes"), ("focus", 2.0),
                                           ("report_inspections", 1)])
def test_bad_options_name_themselves(option, value):
    with pytest.raises(ValueError, match=option):
        make_allocator("dplan", **{option: value})


def test_a_teammate_that_stays_free_beside_its_planned_task_is_planned_around():
    # my plan has robot 1 take task 0 next; it stays free and never claims it (its belief
    # says it inspected task 0, mine missed that): after `stall` windows my planning board
    # takes task 0 as inspected by robot 1, until the task is claimed
    r = robot(stall=2.0)
    r.planner.plan = [[2], [0], []]
    first = r.skip_stalls(view(time=2.0), view(time=2.0).board)
    assert not first.inspected.any()
    r.skip_stalls(view(time=2.5), view(time=2.5).board)
    later = r.skip_stalls(view(time=3.0), view(time=3.0).board)
    assert later.inspected[1, 0] and later.inspected.sum() == 1
    claimed = view(time=3.5, status=[Status.FREE, Status.FREE, Status.ASSIGNED],
                   task=[-1, -1, 0], assigned=[2, -1, -1])
    assert not r.skip_stalls(claimed, claimed.board).inspected.any()


# ----------------------------------------------------------------- inspection reports
def _report(sender, tasks, time=2.05):
    return Message("INSPECTED", sender, time, (tuple(tasks),), schema=INSPECTED)


def test_a_reported_inspection_my_belief_missed_goes_on_my_planning_board():
    # task 1 needs 2 inspections; my belief heard of neither (both PERFORMED lost)
    b = view().board
    one = with_reports(b, {1: frozenset({1})})
    assert one.inspected[1, 1] and one.inspected.sum() == 1
    assert one.remaining.tolist() == [1, 1, 1] and one.on_board.all()
    both = with_reports(b, {1: frozenset({1}), 2: frozenset({1})})
    assert both.remaining[1] == 0 and not both.on_board[1] and both.complete[1]
    assert with_reports(b, {}) is b  # nothing new: the belief itself
    # robot 2 believed to hold task 0 (its PERFORMED lost) reports inspecting it: it is free
    held = view(status=[Status.FREE, Status.FREE, Status.INSPECTING], task=[-1, -1, 0],
                assigned=[2, -1, -1]).board
    freed = with_reports(held, {2: frozenset({0})})
    assert int(freed.status[2]) == Status.FREE and freed.task[2] == -1
    assert freed.assigned[0] == -1 and freed.inspected[2, 0]
    # a report my belief already holds changes nothing
    held = view(inspected=[[0, 0, 0], [0, 1, 0], [0, 0, 0]], remaining=(1, 1, 1)).board
    assert with_reports(held, {1: frozenset({1})}) is held


def test_a_task_reported_complete_is_never_bid_or_claimed():
    # task 1 lies 0.5 m from me, my obvious first claim; two teammates report inspecting it,
    # its last two inspections, which my belief missed
    r = robot()
    act = r.step(view(time=2.0, inbox=(_report(1, [1]), _report(2, [1]))))
    named = [int(p[0]) for p in bids(act)] + ([act.claim] if act.claim >= 0 else [])
    assert named and 1 not in named
    assert all(1 not in lst for lst in r.planner.plan)
    # without the reports it goes there first
    assert [int(p[0]) for p in bids(robot().step(view(time=2.0)))] == [1]


def test_a_robot_reports_its_inspections_after_each_one_and_with_every_bid():
    r = robot()
    first = r.step(view(time=2.0))  # nothing inspected yet: a bid alone
    assert [k for k, _, _ in first.messages] == [BID]
    # it inspected task 1 (its own belief knows): the report goes out at once
    done = [[0, 1, 0], [0, 0, 0], [0, 0, 0]]
    after = r.step(view(time=9.0, inspected=done, remaining=(1, 1, 1)))
    reports = [p for k, p, _ in after.messages if k is INSPECTED]
    assert reports == [((1,),)]
    INSPECTED.check("test", reports[0])  # the declared schema takes it
    # and again with its next bid, not without one
    later = r.step(view(time=9.0 + r.settle * WINDOW, timer=True, inspected=done,
                        remaining=(1, 1, 1)))
    if any(k is BID for k, _, _ in later.messages):
        assert any(k is INSPECTED for k, _, _ in later.messages)
    quiet = robot(report_inspections=False)
    quiet.step(view(time=2.0))
    assert all(k is not INSPECTED for k, _, _ in quiet.step(
        view(time=9.0, inspected=done, remaining=(1, 1, 1))).messages)


def test_inspected_payloads_are_checked():
    assert inspected(((0, 2),), 3) == frozenset({0, 2})
    with pytest.raises(ValueError, match="INSPECTED"):
        inspected(((0, 5),), 3)
