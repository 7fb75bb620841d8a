"""Priorities, deadlines and objectives (issue 34): a task expires at its deadline, no
inspection after it, the metrics and rewards of each objective, and bad input refused by name."""

from __future__ import annotations

import pytest

import mrta_env
from mrta_env.config import ConfigError, TaskSpec

# one robot at the origin facing east; a task 5 m east: at 0.5 m/s it arrives at t = 10 s
ONE = {"num_robots": 1, "start_poses": [(0.0, 0.0, 0.0)], "observation": "none",
       "max_time": 120.0}


def _run(env: mrta_env.MRTAParallelEnv, claims: dict[str, int] | None = None,
         steps: int = 200) -> dict:
    """Reset, claim once (``claims``), then step without claims until the episode ends."""
    env.reset(seed=0)
    first = True
    for _ in range(steps):
        if not env.agents:
            break
        env.step(claims if first and claims else {})
        first = False
    assert not env.agents
    return env.metrics()


def _kinds(env: mrta_env.MRTAParallelEnv) -> list[tuple[str, int]]:
    return [(e.kind, e.task) for e in env.world.events]


@pytest.mark.parametrize("deadline, inspected", [(10.0, False), (10.001, True)])
def test_a_robot_arriving_at_the_deadline_is_too_late(deadline, inspected):
    env = mrta_env.parallel_env(motion="kinematic", tasks=[TaskSpec(5.0, 0.0, 1,
                                                                    deadline=deadline)], **ONE)
    m = _run(env, {"corobot_0": 1})
    times = [e.time for e in env.world.events if e.kind == "expiry"]
    if inspected:
        assert m["end_reason"] == "complete" and m["tasks_missed"] == 0 and not times
        assert env.world.inspections[0][0] == pytest.approx(10.0)
    else:
        assert m["end_reason"] == "expired" and m["tasks_missed"] == 1
        assert times == [10.0]  # at the exact instant
        assert env.world.inspections == []
        assert ("abandon", 0) in _kinds(env)  # the holder was freed
        assert m["tasks"][0]["expired_at"] == 10.0 and m["tasks_completed"] == 0


def test_the_physics_model_expires_at_the_first_tick_at_or_after_the_deadline():
    env = mrta_env.parallel_env(motion="physics", tasks=[TaskSpec(5.0, 0.0, 1,
                                                                  deadline=3.05)], **ONE)
    m = _run(env, {"corobot_0": 1})
    (t,) = [e.time for e in env.world.events if e.kind == "expiry"]
    assert t == pytest.approx(3.1) and m["end_reason"] == "expired"
    assert env.world.inspections == []


def test_an_inspection_under_way_at_the_deadline_is_lost():
    # dwell 4 s: the robot arrives at 10 s and would finish at 14 s; the deadline is 12 s
    env = mrta_env.parallel_env(motion="kinematic", inspection={"dwell_time": 4.0},
                                tasks=[TaskSpec(5.0, 0.0, 1, deadline=12.0)], **ONE)
    m = _run(env, {"corobot_0": 1})
    assert env.world.inspections == [] and m["tasks_missed"] == 1
    assert env.world.status[0] != mrta_env.Status.INSPECTING


def test_a_relative_deadline_counts_from_the_arrival():
    env = mrta_env.parallel_env(motion="kinematic", arrivals={"mode": "scheduled"},
                                deadlines={"reference": "arrival"},
                                tasks=[TaskSpec(5.0, 0.0, 1),
                                       TaskSpec(-5.0, 0.0, 1, arrival_time=10.0,
                                                deadline=5.0)], **ONE)
    _run(env)  # nobody claims: both tasks wait, the second expires 5 s after it arrives
    expiries = [(e.time, e.task) for e in env.world.events if e.kind == "expiry"]
    assert expiries == [(15.0, 1)]


def test_the_penalty_rule_keeps_a_late_task_and_counts_its_lateness():
    env = mrta_env.parallel_env(motion="kinematic", deadlines={"expired": "penalty"},
                                tasks=[TaskSpec(5.0, 0.0, 1, deadline=4.0, priority=3.0)],
                                **ONE)
    m = _run(env, {"corobot_0": 1})
    assert m["end_reason"] == "complete" and m["tasks_missed"] == 1
    assert m["missed_weighted"] == 3.0
    assert m["weighted_lateness"] == pytest.approx(3.0 * (10.0 - 4.0))
    assert m["weighted_completion_time"] == pytest.approx(30.0)


def test_the_weighted_objective_s_time_term_sums_to_the_weighted_completion_time():
    tasks = [TaskSpec(5.0, 0.0, 1, priority=2.0), TaskSpec(-3.0, 0.0, 1, priority=0.5)]
    env = mrta_env.parallel_env(motion="kinematic", objective="weighted_completion",
                                tasks=tasks, **ONE)
    env.reset(seed=0)
    total, first = 0.0, True
    while env.agents:
        claims = {"corobot_0": 1} if first else {}
        if not first and env.world.free[0] and not env.world.board.complete[1]:
            claims = {"corobot_0": 2}
        _, _, _, _, infos = env.step(claims)
        total += infos["corobot_0"]["reward_terms"]["time"] if infos else 0.0
        first = False
    m = env.metrics()
    # task 0 done at 10 s (weight 2), task 1 8 m further at 26 s (weight 0.5)
    assert m["weighted_completion_time"] == pytest.approx(2.0 * 10.0 + 0.5 * 26.0)
    assert total == pytest.approx(m["weighted_completion_time"])
    assert m["objective"] == "weighted_completion"
    assert m["objective_value"] == m["weighted_completion_time"]


def test_the_default_objective_is_the_makespan():
    env = mrta_env.parallel_env(motion="kinematic", tasks=[TaskSpec(5.0, 0.0, 1)], **ONE)
    m = _run(env, {"corobot_0": 1})
    assert m["objective"] == "makespan" and m["objective_value"] == m["completion_time"]
    assert m["tasks_missed"] == 0 and m["weighted_completion_time"] == pytest.approx(10.0)


@pytest.mark.parametrize("kwargs, field", [
    (dict(arrivals={"mode": "scheduled"},
          tasks=[TaskSpec(5.0, 0.0, 1, arrival_time=10.0, deadline=5.0)]), "task.deadline"),
    (dict(tasks=[TaskSpec(5.0, 0.0, 1, deadline=5.0)], coordination="distributed"),
     "task.deadline"),
    (dict(tasks=[TaskSpec(5.0, 0.0, 1)], objective="fastest"), "objective"),
    (dict(tasks=[TaskSpec(5.0, 0.0, 1)], objective="weighted_completion",
          coordination="distributed"), "objective"),
    (dict(tasks=[TaskSpec(5.0, 0.0, 1)], deadlines={"expired": "drop"}), "deadlines.expired"),
    (dict(tasks=[TaskSpec(5.0, 0.0, 1)], deadlines={"reference": "now"}),
     "deadlines.reference"),
])
def test_impossible_deadlines_and_objectives_are_refused_by_name(kwargs, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        mrta_env.parallel_env(motion="kinematic", num_robots=2, observation="none", **kwargs)


@pytest.mark.parametrize("kwargs, field", [
    (dict(priority=0.0), "task.priority"), (dict(priority=float("nan")), "task.priority"),
    (dict(deadline=-1.0), "task.deadline"), (dict(deadline=float("inf")), "task.deadline"),
])
def test_bad_task_priorities_and_deadlines_are_refused_by_name(kwargs, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        TaskSpec(1.0, 1.0, 1, **kwargs)


def test_a_task_file_deadline_before_its_arrival_names_the_line(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("x,y,inspections,arrival_time,deadline,priority\n1,1,1,0,,1\n"
                    "2,2,1,20,10,2\n")
    with pytest.raises(ConfigError, match=r"t\.csv:3: task 1.*task\.deadline"):
        mrta_env.parallel_env(motion="kinematic", num_robots=2, task_file=str(path),
                              arrivals={"mode": "scheduled"})
