"""A teammate that stopped broadcasting (retired and lifted off the floor) is not avoided
for ever at its last pose (``controller.predict_max_age``)."""

import math

import pytest

import mrta_env
from mrta_env.config import ConfigError


def _drive_past_a_retired_teammate(**controller):
    """Robot 0 drives 10 m east to a task; robot 1, 0.3 m beside that path half way along,
    retires at once (``retired_robots="remove"``: lifted off the floor). Returns the seconds
    robot 0 spent under collision prediction and the completion time (s)."""
    env = mrta_env.parallel_env(
        num_robots=2, tasks=[{"x": 5.0, "y": 0.0, "inspections": 1}],
        start_poses=[(-5.0, 0.0, 0.0), (0.0, 0.3, 0.0)], decision_mode="fixed",
        fixed_period=0.1, controller=controller)
    env.reset(seed=0)
    env.step({"corobot_0": 0, "corobot_1": 0})  # robot 1 broadcasts its pose once
    env.retire("corobot_1")
    predict = env.world.layer_names.index("predict")
    spent, action = 0.0, 1
    while env.agents:
        env.step({a: action if a == "corobot_0" else 0 for a in env.agents})
        action = 0
        spent += 0.1 * (env.world.layer[0] == predict)
    return spent, env.metrics()["completion_time"]


def test_a_retired_teammate_is_not_avoided_at_its_last_pose():
    spent, done = _drive_past_a_retired_teammate()
    assert spent == 0.0
    old_spent, old_done = _drive_past_a_retired_teammate(predict_max_age=math.inf)
    assert old_spent > 1.0  # the old rule evades a robot that is no longer there
    assert done < old_done


def test_an_age_limit_within_one_broadcast_is_refused_by_name():
    tasks = [{"x": 5.0, "y": 0.0, "inspections": 1}]
    with pytest.raises(ConfigError, match=r"controller.predict_max_age .*radio.pose_period"):
        mrta_env.parallel_env(num_robots=2, tasks=tasks, controller={"predict_max_age": 1.0},
                              radio={"pose_period": 0.5, "latency": 0.6})
    env = mrta_env.parallel_env(num_robots=2, tasks=tasks, controller={"predict_max_age": 1.2},
                                radio={"pose_period": 0.5, "latency": 0.6})  # 1.2 > 1.1
    assert env.world.pilot.predict_layer.max_age == 1.2
