"""The kinematic motion model: straight lines at constant speed, exact event times."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import mrta_env
import policies
from mrta_env.config import ConfigError, RobotConfig

TOP = RobotConfig().max_wheel_speed  # 0.5 m/s
START = (0.0, -9.2, math.pi / 2)  # the default pose of a one-robot team


def _env(tasks, **kw):
    kw.setdefault("start_poses", [START])
    kw.setdefault("num_robots", len(kw["start_poses"]))
    return mrta_env.parallel_env(tasks=tasks, motion="kinematic", **kw)


def test_straight_line_timing_distance_and_energy_by_hand():
    # 3 m east and 4 m north of the start: 5 m at 0.5 m/s = 10 s
    env = _env([{"x": 3.0, "y": -5.2, "inspections": 1}], start_poses=[(0.0, -9.2, 0.0)])
    env.reset(seed=0)
    env.step({"corobot_0": 1})
    dist = math.hypot(3.0, -5.2 + 9.2)
    (t, agent, task), = env.inspections
    assert agent == "corobot_0" and task == 0
    assert t == pytest.approx(dist / TOP, abs=1e-12)
    metrics = env.metrics()
    robot = metrics["robots"][0]
    assert robot["distance"] == pytest.approx(dist, abs=1e-12)
    cfg = RobotConfig()
    drive_w = cfg.base_power + cfg.rolling_resistance * cfg.mass * 9.81 * TOP / cfg.drive_efficiency
    assert robot["energy"] == pytest.approx(drive_w * dist / TOP, rel=1e-12)
    assert metrics["completion_time"] == pytest.approx(dist / TOP, abs=1e-12)
    assert metrics["all_tasks_complete"] and robot["idle_time"] == 0.0


def test_a_leg_of_length_zero_is_done_at_once_and_nobody_goes_nan():
    # robot 0 claims the task it stands on while robot 1 drives; moving the clock to that
    # same instant once made robot 0's position NaN (0 s x an infinite leg rate)
    tasks = [{"x": -3.0, "y": -5.0, "inspections": 1}, {"x": 3.0, "y": -1.0, "inspections": 1}]
    env = _env(tasks, start_poses=[(-3.0, -5.0, 0.0), (3.0, -5.0, math.pi / 2)])
    env.reset(seed=0)
    w = env.world
    w.claim(1, 1)
    w._after_claims()
    w.claim(0, 0)
    w._after_claims()
    w._move(w.time)
    assert np.isfinite(w.pos).all()
    while env.agents:
        env.step({})
    assert [(a, k) for _, a, k in env.inspections] == [("corobot_0", 0), ("corobot_1", 1)]
    assert env.metrics()["completion_time"] == pytest.approx(4.0 / TOP, abs=1e-12)


def test_a_claim_made_on_the_world_directly_starts_its_leg_at_the_next_advance():
    """``World.claim`` outside ``resolve_claims`` (as a script may call it): the leg starts
    when the clock next moves, and the robot arrives at the straight-line time."""
    task = [{"x": 4.0, "y": -9.2, "inspections": 1}]
    env = _env(task)
    env.reset(seed=0)
    w = env.world
    w.claim(0, 0)
    w.advance("event")
    assert env.inspections[0][0] == pytest.approx(4.0 / TOP, abs=1e-12)


@pytest.mark.parametrize("turns", [False, True])
def test_legs_started_one_by_one_equal_legs_started_together(turns):
    """A few claims start their legs robot by robot on numpy scalars, many as arrays: the
    two paths give the same bits (100 legs, one of length zero in each world: math.atan2
    instead of np.arctan2 would differ in about one leg in 13)."""
    names = ("leg_from", "leg_to", "leg_delta", "leg_rate", "leg_t0", "turn_end", "leg_t1",
             "leg_end", "heading_to")
    m = 20
    for seed in range(5):
        rng = np.random.default_rng(seed)
        tasks = [{"x": float(x), "y": float(y), "inspections": 1}
                 for x, y in rng.uniform(-8.0, 8.0, (m, 2))]
        lattice = [(-7.5 + 3.5 * (k % 5), -7.5 + 4.0 * (k // 5)) for k in range(m)]
        starts = [(x + float(dx), y + float(dy), float(a)) for (x, y), dx, dy, a in
                  zip(lattice, *rng.uniform(-1.0, 1.0, (2, m)), rng.uniform(-3, 3, m))]
        tasks[2] = {"x": starts[2][0], "y": starts[2][1], "inspections": 1}
        worlds = []
        for _ in range(2):
            env = _env(tasks, start_poses=starts, kinematic={"turn_in_place": turns})
            env.reset(seed=0)
            for robot in range(m):
                env.world.claim(robot, robot)
            env.world._claimed = []
            worlds.append(env.world)
        one_by_one, together = worlds
        for robot in range(m):
            one_by_one._start_leg(robot)
        together._start_legs(np.arange(m))
        for name in names:
            a, b = getattr(one_by_one, name), getattr(together, name)
            assert a.tobytes() == b.tobytes(), (seed, name)
        assert one_by_one.leg_rate[2] == 0.0 and np.isfinite(one_by_one.leg_t1).all()


def test_turn_in_place_adds_the_turn_at_the_top_spin_rate():
    # heading north, task due east: a quarter turn first
    task = [{"x": 4.0, "y": -9.2, "inspections": 1}]
    env = _env(task, kinematic={"turn_in_place": True})
    env.reset(seed=0)
    env.step({"corobot_0": 1})
    spin = RobotConfig().max_angular_speed
    assert env.inspections[0][0] == pytest.approx((math.pi / 2) / spin + 4.0 / TOP, abs=1e-9)
    plain = _env(task)
    plain.reset(seed=0)
    plain.step({"corobot_0": 1})
    assert plain.inspections[0][0] == pytest.approx(4.0 / TOP, abs=1e-12)


def test_dwell_and_a_tour_of_two_tasks_with_idle_time():
    tasks = [{"x": 0.0, "y": -8.2, "inspections": 1}, {"x": 0.0, "y": -6.2, "inspections": 1}]
    env = _env(tasks, inspection={"dwell_time": 1.5}, decision_mode="fixed", fixed_period=5.0)
    env.reset(seed=0)
    env.step({"corobot_0": 1})  # 1 m: arrives at 2 s, inspected at 3.5 s, idle to 5 s
    assert env.world.time == pytest.approx(5.0)
    assert env.inspections[0][0] == pytest.approx(3.5)
    env.step({"corobot_0": 2})  # 2 m: arrives at 9 s, inspected at 10.5 s
    while env.agents:
        env.step({})
    assert env.inspections[1][0] == pytest.approx(10.5)
    robot = env.metrics()["robots"][0]
    assert robot["idle_time"] == pytest.approx(1.5)
    assert robot["distance"] == pytest.approx(3.0)


def test_speed_option():
    env = _env([{"x": 0.0, "y": -7.2, "inspections": 1}], kinematic={"speed": 2.0})
    env.reset(seed=0)
    env.step({"corobot_0": 1})
    assert env.inspections[0][0] == pytest.approx(1.0)


def test_truncation_stops_the_clock_at_max_time_exactly():
    env = _env([{"x": 0.0, "y": 9.0, "inspections": 1}], max_time=7.3)
    env.reset(seed=0)
    _, _, term, trunc, _ = env.step({"corobot_0": 1})
    assert trunc["corobot_0"] and not term["corobot_0"]
    assert env.world.time == pytest.approx(7.3)
    assert env.metrics()["robots"][0]["distance"] == pytest.approx(7.3 * TOP)


@pytest.mark.parametrize("name", sorted(s.name for s in policies.specs() if s.kind != "learned"))
def test_every_scripted_allocator_completes_a_thesis_world(name):
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t12_w03"),
                                motion="kinematic")
    metrics = policies.rollout(env, policies.make_allocator(name), seed=1)
    assert metrics["all_tasks_complete"] and not metrics["truncated"]
    assert metrics["inspections"] == sum(t["inspections"] for t in metrics["tasks"])
    assert metrics["collisions"] == 0


def test_same_seed_same_episode_bit_for_bit():
    def run():
        env = mrta_env.parallel_env(num_robots=10, task_file=mrta_env.worlds.path("t18_w01"),
                                    motion="kinematic", sensors={"gps_noise": 0.05},
                                    radio={"loss": 0.2})
        metrics = policies.rollout(env, policies.make_allocator("auction"), seed=3)
        return env.inspections, metrics
    assert run() == run()


def test_pose_broadcasts_are_counted_as_in_the_physics_model():
    env = _env([{"x": 0.0, "y": 0.0, "inspections": 2}],
               start_poses=[(-1.0, -9.0, 0.0), (1.0, -9.0, 0.0)])
    env.reset(seed=0)
    env.step({"corobot_0": 1})
    t = env.world.time
    counts = env.world.radio.counts.sent_by_kind["POSE"]
    # one broadcast per robot at t = 0, 0.5, 1.0, ... up to the clock
    assert counts.tolist() == [math.floor(t / 0.5 + 1e-9) + 1] * 2
    seen = env.world.radio.known_time[0, 1]
    assert seen == pytest.approx(math.floor(t / 0.5 + 1e-9) * 0.5)


# PettingZoo's API tests reset with options={"options": 1} on purpose: the env names the
# option it ignores (ResetOptionWarning, see mrta_env.api.env); expected here
@pytest.mark.filterwarnings("ignore::mrta_env.ResetOptionWarning")
def test_observations_stay_in_their_spaces_and_the_api_holds():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w02"),
                                motion="kinematic", invalid_action="ignore")
    parallel_api_test(env, num_cycles=200)
    obs, infos = env.reset(seed=0)
    alloc = policies.make_allocator("greedy")
    alloc.reset(policies.TeamSpec.from_env(env), 0)
    while env.agents:
        for agent, o in obs.items():
            assert env.observation_space(agent).contains(o), agent
        obs, *_, infos = env.step(alloc.decide(obs, infos).actions)


def test_poisson_arrivals_and_rendering_work_too():
    import os

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    env = mrta_env.parallel_env(render_mode="rgb_array", num_robots=3, motion="kinematic",
                                arrivals={"mode": "poisson", "rate": 0.2, "max_tasks": 4,
                                          "inspections_range": (1, 2)}, max_time=300.0)
    metrics = policies.rollout(env, policies.make_allocator("greedy"), seed=2)
    assert metrics["tasks_arrived"] == 4 and metrics["all_tasks_complete"]
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3
    env.close()


@pytest.mark.parametrize("config, message", [
    ({"motion": "teleport"}, "motion must be one of"),
    ({"motion": "kinematic", "action_mode": "wheels"}, "needs motion='physics'"),
    ({"motion": "kinematic", "kinematic": {"speed": -1.0}}, "kinematic.speed"),
    ({"motion": "kinematic", "kinematic": {"turn_in_place": "yes"}}, "turn_in_place"),
])
def test_bad_motion_configs_name_the_problem(config, message):
    with pytest.raises(ConfigError, match=message):
        mrta_env.parallel_env(num_robots=1, tasks=[{"x": 0, "y": 0, "inspections": 1}],
                              **config)


def test_a_deep_copy_mid_episode_goes_on_as_the_original():
    """A planner may branch an episode with ``copy.deepcopy``: the copy's steps then give the
    original's observations and metrics, bit for bit (the board's kept masks included)."""
    import copy

    from baselines.bench.env import nearest_claims
    from mrta_env.worlds import path as world_path

    env = mrta_env.parallel_env(num_robots=10, task_file=str(world_path("t12_w03")),
                                motion="kinematic")
    obs, infos = env.reset(seed=0)
    for _ in range(5):
        obs, _, _, _, infos = env.step(nearest_claims(obs, infos))
    twin = copy.deepcopy(env)
    steps = 0
    while env.agents:
        actions = nearest_claims(obs, infos)
        obs, _, _, _, infos = env.step(actions)
        twin_obs = twin.step(actions)[0]
        assert obs.keys() == twin_obs.keys()
        for agent in obs:
            assert obs[agent]["observation"].tobytes() == twin_obs[agent]["observation"].tobytes()
        steps += 1
    assert steps > 5 and not twin.agents
    assert env.metrics() == twin.metrics()
