"""Worlds that cannot finish are refused at construction, and episodes end honestly
(issue 11, "Worlds that cannot finish"): unreachable tasks and start poses, Poisson
capacity and obstacles, the truncation metric, observations inside their space."""

from __future__ import annotations

import math

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env import ConfigError, TaskFileError

R = mrta_env.RobotConfig().radius  # 0.25 m, the robot's circumscribed radius
HW = 10.0


def _env(**kwargs):
    kwargs.setdefault("num_robots", 2)
    return mrta_env.parallel_env(**kwargs)


@pytest.mark.parametrize("x, y, what", [
    (HW - 0.1, HW - 0.1, "corner"), (0.0, HW - 0.05, "wall"), (-HW + 0.2, 3.0, "wall"),
])
def test_tasks_a_robot_cannot_reach_are_refused_with_their_index(x, y, what):
    tasks = [{"x": 0.0, "y": 0.0, "inspections": 1}, {"x": x, "y": y, "inspections": 1}]
    with pytest.raises(ConfigError, match=rf"tasks: task 1 at .*{what}"):
        _env(tasks=tasks)


def test_an_unreachable_task_in_a_file_names_the_file_and_line(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("x,y,inspections\n0,0,1\n# near the corner\n9.9,9.9,1\n")
    with pytest.raises(ConfigError, match=r"w\.csv:4: task 1 at \(9\.9, 9\.9\)"):
        _env(task_file=str(path))


def test_a_task_just_inside_the_robot_radius_is_accepted_and_completes():
    tasks = [{"x": HW - R - 0.01, "y": HW - R - 0.01, "inspections": 1}]
    m = policies.rollout(_env(num_robots=1, tasks=tasks, max_time=120),
                         policies.make_allocator("greedy"), seed=0)
    assert m["all_tasks_complete"]


def test_a_task_beside_a_rotated_obstacle_is_checked_against_the_rectangle():
    ob = {"x": 0.0, "y": 0.0, "width": 4.0, "height": 1.0, "angle": math.pi / 4}
    c = math.sqrt(0.5)
    # 0.1 m beyond the end of the box, along its long axis: too close for a robot
    near = (2.1 * c, 2.1 * c)
    with pytest.raises(ConfigError, match="task 0 .*obstacle"):
        _env(tasks=[{"x": near[0], "y": near[1], "inspections": 1}],
             arena={"obstacles": [ob]})
    # beside its long side, well inside its enclosing circle, yet R + 0.05 m from the box
    side = -(0.5 + R + 0.05) * c, (0.5 + R + 0.05) * c
    _env(tasks=[{"x": side[0], "y": side[1], "inspections": 1}], arena={"obstacles": [ob]})


def test_a_task_walled_off_by_obstacles_is_refused():
    # a box of four walls around (5, 5): the robots start outside it
    walls = [{"x": 5.0, "y": 6.5, "width": 3.2, "height": 0.2},
             {"x": 5.0, "y": 3.5, "width": 3.2, "height": 0.2},
             {"x": 3.5, "y": 5.0, "width": 0.2, "height": 3.2},
             {"x": 6.5, "y": 5.0, "width": 0.2, "height": 3.2}]
    with pytest.raises(ConfigError, match="task 0 .*walled off"):
        _env(tasks=[{"x": 5.0, "y": 5.0, "inspections": 1}], arena={"obstacles": walls})


def test_start_poses_inside_an_obstacle_or_overlapping_are_refused():
    ob = {"x": 0.0, "y": 0.0, "width": 2.0, "height": 2.0}
    tasks = [{"x": 5.0, "y": 5.0, "inspections": 1}]
    with pytest.raises(ConfigError, match=r"start_poses\[1\] .*obstacle"):
        _env(tasks=tasks, arena={"obstacles": [ob]},
             start_poses=[(-5.0, -5.0, 0.0), (0.5, 1.1, 0.0)])
    with pytest.raises(ConfigError, match=r"start_poses\[0\] and \[1\] overlap"):
        _env(tasks=tasks, start_poses=[(-5.0, -5.0, 0.0), (-5.0, -4.7, 0.0)])
    # the default deployment along the south wall under an obstacle
    with pytest.raises(ConfigError, match=r"default start pose\[0\] .*obstacle.*give start_poses"):
        _env(tasks=tasks, arena={"obstacles": [
            {"x": 0.0, "y": -9.0, "width": 4.0, "height": 1.0}]})


def test_poisson_arrivals_on_a_crowded_board_wait_for_room_instead_of_crashing():
    env = mrta_env.parallel_env(num_robots=5, arena={"width": 6.0, "height": 6.0},
                                arrivals={"mode": "poisson", "rate": 1.0, "max_tasks": 24,
                                          "inspections_range": (1, 3)}, max_time=300.0)
    m = policies.rollout(env, policies.make_allocator("greedy"), seed=0)
    assert m["tasks_arrived"] == 24 and m["all_tasks_complete"]
    assert m["arrivals_deferred"] > 0
    xy = env.world.board.xy
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    times = env.world.board.arrival_time
    done = env.world.board.completion_time
    for i in range(24):  # no two tasks on the board at once closer than min_separation
        for j in range(i):
            overlap = times[i] < done[j] and times[j] < done[i]
            assert not overlap or d[i, j] >= 2.0 - 1e-9


def test_poisson_initial_tasks_that_cannot_fit_are_refused_at_construction():
    with pytest.raises(ConfigError, match=r"arrivals\.initial.*at most 9"):
        mrta_env.parallel_env(num_robots=5, arena={"width": 6.0, "height": 6.0},
                              arrivals={"mode": "poisson", "max_tasks": 12, "initial": 12,
                                        "inspections_range": (1, 2)})


def test_poisson_places_tasks_outside_obstacles_and_within_reach():
    ob = {"x": 0.0, "y": 0.0, "width": 12.0, "height": 10.0}
    for seed in range(4):
        env = mrta_env.parallel_env(num_robots=5, arena={"obstacles": [ob]},
                                    arrivals={"mode": "poisson", "max_tasks": 6,
                                              "initial": 6})
        env.reset(seed=seed)
        xy = env.world.board.xy
        outside = (np.abs(xy[:, 0]) - 6.0 >= R) | (np.abs(xy[:, 1]) - 5.0 >= R)
        assert outside.all(), xy


def test_truncated_follows_the_env_when_a_late_task_is_still_to_come():
    tasks = [{"x": 0.0, "y": 0.0, "inspections": 1},
             {"x": 3.0, "y": 3.0, "inspections": 1, "arrival_time": 500.0}]
    env = _env(tasks=tasks, arrivals="scheduled", max_time=100.0)
    obs, _ = env.reset(seed=0)
    truncations = {}
    while env.agents:  # claim task 0 (action 1) whenever it is claimable: it completes
        actions = {a: int(obs[a]["action_mask"][1]) for a in env.agents}
        obs, _, _, truncations, _ = env.step(actions)
    assert env.world.board.complete[0] and not env.world.board.arrived[1]
    assert truncations and all(truncations.values())
    m = env.metrics()
    assert m["truncated"] and not m["all_tasks_complete"]


def test_runs_csv_shows_a_truncated_run(tmp_path):
    from baselines.grid import task_list_runs
    from baselines.runner import run_one

    tasks = (mrta_env.TaskSpec(0.0, 0.0, 1),
             mrta_env.TaskSpec(3.0, 3.0, 1, arrival_time=500.0))
    (spec,) = task_list_runs("greedy", 2, {"late": tasks}, seed=0,
                             env={"arrivals": "scheduled", "max_time": 100.0})
    row, _ = run_one(spec)
    assert row["error"] == "" and row["truncated"] is True
    assert row["all_tasks_complete"] is False


ODD = [
    {"max_time": 10.05, "radio": {"pose_period": 20.0}, "decision_mode": "fixed"},
    {"max_time": 7.33, "decision_mode": "fixed", "fixed_period": 2.0},
    {"max_time": 5.01, "action_mode": "wheels", "sensors": {"gps_noise": 0.3}},
    {"max_time": 9.99, "radio": {"pose_period": 0.3, "latency": 0.7}},
    {"max_time": 12.345, "sensors": {"ir_noise": 0.2, "gps_noise": 0.05},
     "decision_mode": "event", "redecide_after": 0.3},
]


@pytest.mark.parametrize("extra", ODD, ids=range(len(ODD)))
def test_every_observation_lies_in_its_space_in_odd_configs(extra):
    tasks = [{"x": 8.0, "y": 8.0, "inspections": 2}, {"x": -8.0, "y": 7.0, "inspections": 1}]
    env = _env(num_robots=3, tasks=tasks, **extra)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    steps = 0
    while env.agents:
        for a, o in obs.items():
            space = env.observation_space(a)
            assert space.contains(o), (a, env.world.time, o["observation"])
        if extra.get("action_mode") == "wheels":
            actions = {a: env.action_space(a).sample() for a in env.agents}
        else:
            actions = {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"])))
                       for a in env.agents}
        obs, *_ = env.step(actions)
        steps += 1
    assert steps > 0
    for a, o in obs.items():
        assert env.observation_space(a).contains(o), (a, env.world.time)


def test_task_file_errors_are_config_errors():
    assert issubclass(TaskFileError, ConfigError)
