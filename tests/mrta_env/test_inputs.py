"""Inputs that used to reach a raw traceback or a silent wrong value (issue 11, "Inputs"):
task-file encodings and number grammar, exact round trips, config types, numpy scalars,
physically meaningless configs and the obstacle fit."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

import mrta_env
from mrta_env import (
    ConfigError,
    TaskFileError,
    TaskSpec,
    make_config,
    read_task_file,
    write_task_file,
)
from mrta_env.config.physics import PhysicsWarning
from mrta_env.sim.messages import ACCEPT

ONE = [{"x": 0.0, "y": 0.0, "inspections": 1}]


# ------------------------------------------------------------------ task files
def test_a_utf8_bom_as_excel_writes_reads_fine(tmp_path):
    path = tmp_path / "excel.csv"
    path.write_bytes(b"\xef\xbb\xbfx,y,inspections\r\n1.5,2,3\r\n")
    assert read_task_file(path) == [TaskSpec(1.5, 2.0, 3)]


def test_a_non_utf8_file_names_the_file_and_line(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes("x,y,inspections\n1,2,3\n# caf\xe9\n".encode("latin-1"))
    with pytest.raises(TaskFileError, match=r"latin1\.csv:3: .*UTF-8"):
        read_task_file(path)


@pytest.mark.parametrize("cell, column", [("1_0", "x"), ("١", "x"), ("0x10", "x"),
                                          (" 1e", "x"), ("1_0", "inspections")])
def test_numbers_follow_a_strict_grammar(tmp_path, cell, column):
    row = {"x": "1", "y": "2", "inspections": "3"}
    row[column] = cell
    path = tmp_path / "odd.csv"
    path.write_text("x,y,inspections\n" + ",".join(row.values()) + "\n", encoding="utf-8")
    with pytest.raises(TaskFileError, match=rf"odd\.csv:2: column '{column}'"):
        read_task_file(path)


def test_plain_numbers_still_read(tmp_path):
    path = tmp_path / "ok.csv"
    path.write_text("x,y,inspections,arrival_time\n-1.5e0,+.25,3,1E2\n4.,-0,+2,0\n")
    assert read_task_file(path) == [TaskSpec(-1.5, 0.25, 3, arrival_time=100.0),
                                    TaskSpec(4.0, 0.0, 2)]


def test_write_task_file_round_trips_exactly(tmp_path):
    tasks = [TaskSpec(1.2345678, -9.87654321, 3, arrival_time=1234567.0, deadline=2e6,
                      priority=1 / 3),
             TaskSpec(0.1 + 0.2, 5e-324, 1, arrival_time=0.0, deadline=None, priority=2.0)]
    path = tmp_path / "w.csv"
    write_task_file(path, tasks)
    assert read_task_file(path) == tasks


def test_write_task_file_keeps_short_numbers_short(tmp_path):
    path = tmp_path / "w.csv"
    write_task_file(path, [TaskSpec(3.0, -2.25, 4)])
    assert path.read_text().splitlines()[1] == "3,-2.25,4"


# ------------------------------------------------------------------ config types
@pytest.mark.parametrize("kwargs, fragment", [
    ({"task_file": 123}, "task_file"),
    ({"arrivals": {"mode": "poisson", "inspections_range": (3,)}},
     "arrivals.inspections_range"),
    ({"arrivals": {"mode": "poisson", "inspections_range": (1.5, 3)}},
     "arrivals.inspections_range"),
    ({"max_time": "100"}, "max_time"),
    ({"max_time": 1 + 2j}, "max_time"),
    ({"num_robots": 2.5}, "num_robots"),
    ({"start_poses": [(0.0, -9.0)] * 5}, "start_poses"),
    ({"robot": {"mass": [5.0]}}, "robot.mass"),
    ({"sensors": {"ir_angles": "abc"}}, "sensors.ir_angles"),
])
def test_wrong_types_are_config_errors_naming_the_key(kwargs, fragment):
    base = {} if "arrivals" in kwargs or "task_file" in kwargs else {"tasks": ONE}
    with pytest.raises(ConfigError, match=fragment.replace(".", r"\.")):
        make_config(**base, **kwargs)


def test_numpy_scalars_are_accepted_and_become_python_numbers():
    cfg = make_config(num_robots=np.int64(5), max_time=np.float32(100),
                      tasks=[{"x": np.float64(1.5), "y": np.int32(2),
                              "inspections": np.int16(3)}],
                      robot={"mass": np.float32(5.0)},
                      arrivals={"mode": "static", "inspections_range": np.array([1, 2])})
    plain = make_config(num_robots=5, max_time=100.0,
                        tasks=[{"x": 1.5, "y": 2.0, "inspections": 3}], robot={"mass": 5.0},
                        arrivals={"mode": "static", "inspections_range": (1, 2)})
    assert cfg == plain and hash(cfg) == hash(plain)
    assert type(cfg.num_robots) is int and type(cfg.max_time) is float
    assert type(cfg.tasks[0].y) is float and type(cfg.tasks[0].inspections) is int
    from dataclasses import asdict
    json.dumps(asdict(cfg))  # JSON-serialisable, no numpy left


def test_a_path_object_is_a_task_file(world_file):
    cfg = make_config(task_file=world_file)
    assert cfg.task_file == str(world_file)


def test_broadcast_copies_must_be_a_whole_number():
    env = mrta_env.parallel_env(num_robots=2, tasks=ONE)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"corobot_0.*copies"):
        env.broadcast("corobot_0", ACCEPT, copies=2.5)
    with pytest.raises(ValueError, match=r"corobot_0.*copies"):
        env.broadcast("corobot_0", ACCEPT, copies="2")
    with pytest.raises(ValueError, match=r"corobot_0.*copies"):
        env.broadcast("corobot_0", ACCEPT, copies=-1)
    env.broadcast("corobot_0", ACCEPT, copies=np.int64(2))
    assert env.metrics()["robots"][0]["messages_sent"] >= 2


@pytest.mark.parametrize("action", [["a", "b"], [1 + 1j, 0.0], np.array([0.1j, 0]),
                                    {"left": 0.1}, [True, False]])
def test_odd_wheel_actions_are_value_errors_naming_the_agent(action):
    env = mrta_env.parallel_env(num_robots=2, tasks=ONE, action_mode="wheels")
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's ComplexWarning must not be the answer
        with pytest.raises(ValueError, match="corobot_1"):
            env.step({"corobot_0": [0.1, 0.1], "corobot_1": action})


# ------------------------------------------------------------------ physics
@pytest.mark.parametrize("kwargs, fragment", [
    ({"physics_dt": 1.0, "control_period": 1.0, "fixed_period": 1.0,
      "controller": {"predict_period": 1.0}}, "physics_dt"),
    ({"robot": {"lateral_friction": 0.0}}, "robot.lateral_friction"),
    ({"robot": {"max_wheel_speed": 20.0}}, "robot.max_wheel_speed"),
    ({"robot": {"max_wheel_speed": 8.0}, "inspection": {"radius": 0.3},
      "physics_dt": 1 / 600}, "inspection.radius"),
])
def test_physically_meaningless_configs_are_rejected_with_the_reason(kwargs, fragment):
    with pytest.raises(ConfigError, match=fragment.replace(".", r"\.")):
        make_config(tasks=ONE, **kwargs)


def test_weak_friction_is_warned_about():
    with pytest.warns(PhysicsWarning, match="lateral_friction"):
        make_config(tasks=ONE, robot={"lateral_friction": 0.05})


def test_the_defaults_pass_the_physics_checks_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error", PhysicsWarning)
        make_config(tasks=ONE)
        make_config(tasks=ONE, physics_dt=0.02, control_period=0.1)


# ------------------------------------------------------------------ obstacle fit
def test_the_obstacle_fit_uses_the_rectangle_not_its_circle():
    cfg = make_config(tasks=ONE, arena={"obstacles": [
        {"x": 0.0, "y": -9.0, "width": 4.0, "height": 1.0}]})
    assert cfg.arena.obstacles[0].width == 4.0
    # rotated by 90 degrees it is 4 m tall and no longer fits at y = -9
    with pytest.raises(ConfigError, match="does not fit"):
        make_config(tasks=ONE, arena={"obstacles": [
            {"x": 0.0, "y": -9.0, "width": 4.0, "height": 1.0, "angle": math.pi / 2}]})
