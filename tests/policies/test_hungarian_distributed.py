"""The distributed offline Hungarian (policies.hungarian.robot) against issue 35: radio
latency at the start-up, the storm of pass bids, late tasks, the master's failure."""

from __future__ import annotations

import numpy as np

import mrta_env
import policies
from baselines.bench.fuzz import Case, run_case, wall_limit
from mrta_env import BoardView, Message, Status
from policies import RobotView
from policies.common.messages import BID, PLAN
from policies.hungarian import ScheduleRobot

WINDOW = 0.5


def _episode(robots=5, world="t06_w00", **cfg):
    alloc = policies.make_allocator("hungarian")
    env = policies.make_env(alloc, num_robots=robots, task_file=mrta_env.worlds.path(world),
                            motion="kinematic", coordination="distributed", **cfg)
    with wall_limit(60):
        return policies.rollout(env, alloc, seed=0, max_steps=20_000), env


def test_with_radio_latency_the_team_still_follows_the_master_s_plan():
    # with 0.1 s of latency nobody had heard anyone at t = 0: robots 1..4 each took
    # themselves for the master, planned an empty schedule, retired, and 0 of 6 tasks
    # were done (the master alone did one inspection of each)
    m, env = _episode(radio={"latency": 0.1})
    assert m["all_tasks_complete"] and m["end_reason"] == "complete"
    assert not [e for e in env.world.events if e.kind == "retire" and e.time < 2.0]


def _view(me, m, time, inbox=(), timer=False):
    """Robot ``me``'s view of 2 open tasks; every teammate believed free and in play."""
    txy = np.array([[1.0, 0.0], [3.0, 0.0]])
    ones = np.ones(2, np.int64)
    board = BoardView(time=time, task_xy=txy, required=ones, remaining=ones.copy(),
                      on_board=ones > 0, complete=ones == 0, assigned=np.full(2, -1),
                      inspected=np.zeros((m, 2), bool),
                      poses=np.column_stack([np.arange(m, dtype=float), np.zeros((m, 2))]),
                      status=np.full(m, Status.FREE), task=np.full(m, -1), events=(),
                      more_arrivals=False)
    return RobotView(agent=f"corobot_{me}", index=me, time=time, mask=ones > 0, board=board,
                     inbox=tuple(inbox), timer=timer, bid_window=WINDOW)


def test_a_robot_without_a_plan_asks_for_it_once_per_window_however_much_mail_comes():
    # it sent a pass BID at every step it was woken for: with latency 0 the teammates' bids
    # woke it again at the same instant, for ever (the livelock guard raised)
    robot = ScheduleRobot(2, 3, np.random.default_rng(0))
    robot.act(_view(2, 3, 1.0, timer=True))  # the start-up ended; no plan came yet
    bids = []
    for t in (1.0, 1.0, 1.2, 1.5, 1.5, 1.5, 1.7, 1.9, 2.0, 2.0):
        mail = [Message("BID", 1, t, (2, 0.0), 0, schema=BID)]
        bids += [msg for msg in robot.act(_view(2, 3, t, inbox=mail)).messages
                 if msg[0] is BID]
    assert len(bids) == 2  # at 1.5 s and at 2.0 s


def test_without_latency_lossy_pass_bids_do_not_livelock():
    # the fuzzer's case (8 robots, loss 0.5, a 2 m radio range): 10,000 steps at t = 1 s
    case = Case(allocator="hungarian", robots=8, tasks=(
        (0.97, -2.05, 3, 0.0), (-0.95, 2.69, 1, 0.0), (2.22, 2.91, 1, 12.7),
        (1.24, 1.12, 1, 0.0), (3.54, -2.03, 1, 0.0), (3.33, -0.92, 2, 0.0),
        (-3.61, -1.66, 3, 54.5)), loss=0.5, latency=0.0, range=2.0, seed=51005)
    out = run_case(case, twice=False, wall_s=60)
    assert out.problems == [] and out.steps < 5_000


def test_a_task_arriving_late_is_done_as_in_the_ideal_mode():
    # the late task arrived the instant before its announcement reached robots 1 and 2,
    # whose schedules were done: they retired at once and the task was stranded
    tasks = [{"x": 1.0, "y": 1.0, "inspections": 1, "arrival_time": 0.0},
             {"x": -3.0, "y": 2.0, "inspections": 2, "arrival_time": 100.0}]
    out = {}
    for coordination in ("ideal", "distributed"):
        alloc = policies.make_allocator("hungarian")
        env = policies.make_env(alloc, num_robots=3, tasks=tasks, arrivals="scheduled",
                                motion="kinematic", coordination=coordination)
        with wall_limit(60):
            out[coordination] = policies.rollout(env, alloc, seed=0, max_steps=5_000)
    assert out["ideal"]["all_tasks_complete"]
    assert out["distributed"]["all_tasks_complete"], out["distributed"].get("end_reason")


def test_the_master_failing_at_once_and_its_successor_later_is_no_error():
    # ValueError: corobot_1 is out of play and cannot send: the team acted for the robot
    # that had failed in the step before
    m, env = _episode(faults={"schedule": [(0.0, 0), (5.0, 1)]})
    assert m["end_reason"] in ("complete", "stranded")
    assert not env.agents
    assert all(a != "corobot_1" or t < 5.0 for t, a, _ in env.inspections)


def test_a_plan_answers_a_request_with_a_plan_number_never_minus_one():
    # a robot that became master after the first master failed answered requests with the
    # plan number -1 (it had never planned): the env refused seq -1 with a ValueError
    robot = ScheduleRobot(1, 3, np.random.default_rng(0))
    robot.act(_view(1, 3, 1.0, timer=True))
    lost = _view(1, 3, 9.0, inbox=[Message("BID", 2, 9.0, (2, 0.0), 0, schema=BID)])
    lost.board.status[0] = Status.RETIRED  # it believes the master lost: it is master now
    lost.board.on_board[:] = False  # and it heard of no task (a short radio range)
    lost.board.required[:] = 0
    lost.mask[:] = False
    act = robot.act(lost)
    plans = [msg for msg in act.messages if msg[0] is PLAN]
    assert plans and all(seq >= 0 for _, _, seq in plans)


def _done_schedule_view(me, time, inspected_by_me):
    """Robot ``me`` of 3, holding plan 0 with an empty schedule for itself, at ``time``;
    ``inspected_by_me``: the tasks its belief says it inspected (both stay open)."""
    view = _view(me, 3, time, inbox=[
        Message("PLAN", 0, time, (r, (0, 1) if r != me else ()), 0, schema=PLAN)
        for r in range(3)])
    for task in inspected_by_me:
        view.board.inspected[me, task] = True
        view.mask[task] = False
    return view


def test_a_robot_whose_schedule_is_done_stays_while_a_task_it_could_inspect_is_open():
    # robots with done (or empty) schedules retired at once: after a teammate failed, the
    # master's new plan had too few robots left for a task (stranded by retirements at
    # 20 robots, loss 0.2, robot 1 failing at 30 s, t06_w02)
    robot = ScheduleRobot(2, 3, np.random.default_rng(0))
    robot.act(_view(2, 3, 1.0, timer=True))
    assert not robot.act(_done_schedule_view(2, 2.0, ())).retire
    assert robot.act(_done_schedule_view(2, 2.5, (0, 1))).retire  # useless now


def test_the_master_stays_until_it_believes_every_task_complete():
    # the master (robot 0, the one that read the task list) retired with its schedule done;
    # the announcing passed to a robot that had missed a TASK message, whose re-plan left
    # the task out, and the episode was truncated at 1,800 s
    robot = ScheduleRobot(0, 3, np.random.default_rng(0))
    robot.act(_view(0, 3, 1.0, timer=True))
    assert not robot.act(_done_schedule_view(0, 2.0, (0, 1))).retire
    view = _done_schedule_view(0, 2.5, (0, 1))
    view.board.on_board[:] = False
    view.board.complete[:] = True
    assert robot.act(view).retire


def test_with_loss_and_a_failure_at_20_robots_every_task_completes():
    # issue 32's bench: truncated at 1,800 s on t06_w00 (the master had retired, see above)
    # and stranded by retirements on t06_w02
    for world in ("t06_w00", "t06_w02"):
        m, _ = _episode(robots=20, world=world, radio={"loss": 0.2},
                        faults={"schedule": [(30.0, 1)]})
        assert m["all_tasks_complete"] and not m["truncated"], (world, m["end_reason"])


def test_a_robot_reports_a_planned_task_it_had_inspected_and_the_master_replans():
    # the master's belief had lost robot 7's PERFORMED of a task and planned the task's last
    # inspection for robot 7 again: 7 skipped it, every schedule ended with the task one
    # inspection short, and the episode was truncated (10 robots, loss 0.2, t18_w00)
    robot = ScheduleRobot(2, 3, np.random.default_rng(0))
    robot.act(_view(2, 3, 1.0, timer=True))
    view = _view(2, 3, 2.0, inbox=[Message("PLAN", 0, 2.0, (2, (0, 1)), 0, schema=PLAN)])
    view.board.inspected[2, 0] = True
    view.mask[0] = False
    reports = [m for m in robot.act(view).messages if m[0] is BID]
    assert [m[1] for m in reports] == [(0, 0.0)]  # task 0 < n: a report, not a pass
    again = _view(2, 3, 2.1)
    again.board.inspected[2, 0] = True
    assert not [m for m in robot.act(again).messages if m[0] is BID and m[1][0] == 0]
    master = ScheduleRobot(0, 3, np.random.default_rng(0))
    first = master.act(_view(0, 3, 1.0, timer=True))
    planned = {m[1][0]: m[1][1] for m in first.messages if m[0] is PLAN}
    who = next(r for r, tasks in planned.items() if 0 in tasks)
    report = Message("BID", who, 2.0, (0, 0.0), 0, schema=BID)
    act = master.act(_view(0, 3, 2.0, inbox=[report]))
    replanned = {m[1][0]: m[1][1] for m in act.messages if m[0] is PLAN}
    assert replanned and all(seq == 1 for m in act.messages if m[0] is PLAN for seq in [m[2]])
    assert 0 not in master.plans[who]
