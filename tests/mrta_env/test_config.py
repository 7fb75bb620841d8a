"""Config validation: unknown keys and bad values get errors that name them."""

import math

import pytest

from mrta_env import ConfigError, EnvConfig, make_config


def test_unknown_top_level_key_is_named():
    with pytest.raises(ConfigError, match="'num_robts'"):
        make_config(num_robts=3, tasks=[{"x": 0, "y": 0, "inspections": 1}])


def test_unknown_nested_key_is_named_with_its_section():
    with pytest.raises(ConfigError, match=r"in robot: 'max_sped'"):
        make_config(robot={"max_sped": 1.0}, tasks=[{"x": 0, "y": 0, "inspections": 1}])


def test_unknown_task_key_is_named():
    with pytest.raises(ConfigError, match="'inspection'"):
        make_config(tasks=[{"x": 0, "y": 0, "inspection": 1}])


@pytest.mark.parametrize("kwargs, fragment", [
    ({"num_robots": 0}, "num_robots"),
    ({"max_time": math.nan}, "max_time"),
    ({"physics_dt": 0.03}, "whole number"),
    ({"decision_mode": "sometimes"}, "decision_mode"),
    ({"action_mode": "teleport"}, "action_mode"),
    ({"robot": {"mass": -1.0}}, "robot.mass"),
    ({"radio": {"loss": 1.0}}, "radio.loss"),
    ({"sensors": {"ir_range": math.inf}}, "sensors.ir_range"),
    ({"arrivals": {"mode": "random"}}, "arrivals.mode"),
    ({"controller": {"predict_period": 0.15}}, "predict_period"),
    ({"fixed_period": 0.25}, "fixed_period"),
    ({"observation": "everything"}, "observation"),
    ({"retired_robots": "vanish"}, "retired_robots"),
])
def test_bad_values_are_named(kwargs, fragment):
    with pytest.raises(ConfigError, match=fragment):
        make_config(tasks=[{"x": 0, "y": 0, "inspections": 1}], **kwargs)


def test_tasks_needed_unless_poisson():
    with pytest.raises(ConfigError, match="needs task_file or tasks"):
        make_config(num_robots=3)
    cfg = make_config(num_robots=5, arrivals="poisson")
    assert cfg.arrivals.mode == "poisson"


def test_from_dict_builds_nested_sections():
    cfg = EnvConfig.from_dict({"num_robots": 4, "tasks": [{"x": 1, "y": 2, "inspections": 3}],
                               "radio": {"loss": 0.25}, "arrivals": {"mode": "scheduled"}})
    assert cfg.radio.loss == 0.25
    assert cfg.tasks[0].inspections == 3
    assert cfg.substeps == 6
