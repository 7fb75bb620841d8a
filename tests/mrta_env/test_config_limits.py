"""The limits of a config (issue 35, "Limits that are missing"): every period has a physical
lower bound, refused by name, and a team whose tables of robot pairs would not fit in memory
is refused at construction saying the size."""

from __future__ import annotations

import time

import numpy as np
import pytest

import mrta_env
from mrta_env import ConfigError, ControllerConfig, RadioConfig
from mrta_env.config import DistributedConfig
from mrta_env.config.limits import MAX_STATE_BYTES, check_state_size, state_bytes
from mrta_env.sim.deployment import closest_overlap, validate_poses

ONE = [{"x": 0.0, "y": 0.0, "inspections": 1}]


def _config(**kw):
    return mrta_env.make_config(num_robots=2, tasks=ONE, **kw)


@pytest.mark.parametrize("key", ["radio.pose_period", "distributed.announce_period",
                                 "distributed.bid_window", "distributed.heartbeat_timeout",
                                 "controller.predict_period"])
def test_a_section_alone_refuses_a_period_below_a_millisecond(key):
    section, name = key.split(".")
    cls = {"radio": RadioConfig, "distributed": DistributedConfig,
           "controller": ControllerConfig}[section]
    with pytest.raises(ConfigError, match=rf"{key} must be at least 0.001 s, got 1e-09"):
        cls(**{name: 1e-9})
    cls(**{name: 1e-3})  # the bound itself is allowed


# each period just below its bound in an otherwise default config, and the bound named
BELOW = [
    ({"physics_dt": 5e-4, "control_period": 5e-4, "fixed_period": 1e-3,
      "controller": {"predict_period": 1e-3}}, "physics_dt must be at least 0.001 s"),
    ({"control_period": 1e-9}, "control_period must be at least 0.0166667 s"),
    ({"fixed_period": 1e-9}, r"fixed_period must be at least 0.1 s \(control_period"),
    ({"redecide_after": 0.05}, "redecide_after must be at least 0.1 s"),
    ({"max_time": 1e-9}, "max_time must be at least 0.1 s"),
    ({"controller": {"predict_period": 1e-9}}, "controller.predict_period must be at least"),
    ({"radio": {"pose_period": 1e-9}}, "radio.pose_period must be at least 0.001 s"),
    ({"radio": {"pose_period": 0.05}}, "radio.pose_period must be at least 0.1 s"),
    ({"distributed": {"announce_period": 1e-9}}, "distributed.announce_period must be at"),
    ({"distributed": {"announce_period": 0.05}}, "distributed.announce_period must be at"),
    ({"distributed": {"bid_window": 0.05}}, "distributed.bid_window must be at least 0.1 s"),
    ({"coordination": "distributed", "distributed": {"heartbeat_timeout": 0.5}},
     r"distributed.heartbeat_timeout \(0.5 s\) must exceed radio.pose_period"),
    ({"coordination": "distributed", "radio": {"latency": 5.0}},
     r"distributed.heartbeat_timeout \(5 s\) must exceed .* \(5.5 s\)"),
]


@pytest.mark.parametrize("overrides, message", BELOW, ids=[m.split()[0] for _, m in BELOW])
def test_every_period_below_its_bound_is_refused_by_name(overrides, message):
    with pytest.raises(ConfigError, match=message):
        _config(**overrides)


def test_the_bounds_themselves_and_the_defaults_are_accepted():
    _config()
    _config(coordination="distributed")
    _config(fixed_period=0.1, redecide_after=0.1, max_time=0.1, radio={"pose_period": 0.1},
            controller={"predict_period": 0.1},
            distributed={"announce_period": 0.1, "bid_window": 0.1})
    _config(physics_dt=0.001, control_period=0.001, fixed_period=0.001, redecide_after=0.001,
            controller={"predict_period": 0.001})
    # the heartbeat rule is the distributed mode's: an ideal team ignores that section
    _config(radio={"latency": 5.0})


def test_a_kinematic_episode_at_the_shortest_pose_period_finishes():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w00"),
                                motion="kinematic", coordination="distributed",
                                radio={"pose_period": 0.1},
                                distributed={"announce_period": 0.1, "bid_window": 0.1,
                                             "heartbeat_timeout": 0.2})
    obs, _ = env.reset(seed=0)
    steps = 0
    while env.agents and steps < 5000:
        obs, *_ = env.step({a: int(np.flatnonzero(obs[a]["action_mask"])[-1])
                            for a in env.agents})
        steps += 1
    assert not env.agents, "the episode did not end"
    env.close()


# ----------------------------------------------------------------------- memory
def test_a_huge_team_is_refused_at_construction_saying_the_size():
    start = time.perf_counter()
    with pytest.raises(ConfigError, match=r"num_robots=100000 .* needs about 745\.1 GiB .*"
                                          r"limit of 4\.0 GiB"):
        mrta_env.parallel_env(num_robots=100_000, arena={"width": 2000.0, "height": 2000.0},
                              task_file=mrta_env.worlds.path("t06_w00"))
    with pytest.raises(ConfigError, match=r"beliefs"):
        mrta_env.parallel_env(num_robots=100_000, arena={"width": 2000.0, "height": 2000.0},
                              task_file=mrta_env.worlds.path("t06_w00"),
                              coordination="distributed")
    assert time.perf_counter() - start < 5.0  # refused before anything of that size exists


def test_the_estimate_covers_the_tables_the_world_holds():
    m = 7
    env = mrta_env.parallel_env(num_robots=m, task_file=mrta_env.worlds.path("t06_w00"),
                                motion="kinematic", coordination="distributed")
    env.reset(seed=0)
    radio, beliefs = env.world.radio, env.world.coordination.beliefs
    held = {"radio": radio.known_pose.nbytes + radio.known_time.nbytes,
            "beliefs": sum(getattr(beliefs, k).nbytes for k in
                           ("known", "left", "done_by", "holder", "heard", "mate_task"))}
    estimate = state_bytes(m, env.world.capacity, distributed=True)
    assert estimate["radio"] >= held["radio"]
    assert estimate["beliefs"] == held["beliefs"]
    env.close()
    assert set(state_bytes(m, 6, distributed=False)) == {"radio"}


def test_the_limit_is_a_bound_not_a_guess():
    cfg = _config()
    check_state_size(cfg, 1)
    with pytest.raises(ConfigError, match="limit of"):
        check_state_size(cfg, 1, limit=sum(state_bytes(2, 1, False).values()) - 1)
    # the largest ideal team within the limit, and one robot more
    m = int((MAX_STATE_BYTES / sum(state_bytes(1, 1, False).values())) ** 0.5)
    assert sum(state_bytes(m, 24, False).values()) <= MAX_STATE_BYTES
    assert sum(state_bytes(m + 1, 24, False).values()) > MAX_STATE_BYTES


# ----------------------------------------------------------------------- overlaps
def _brute(xy: np.ndarray, gap: float):
    d2 = ((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1)
    d2[np.tril_indices(len(xy))] = np.inf
    if len(xy) < 2 or d2.min() >= gap ** 2:
        return None
    i, j = np.unravel_index(np.argmin(d2), d2.shape)
    return int(i), int(j)


@pytest.mark.parametrize("seed", range(40))
def test_closest_overlap_is_the_pair_a_full_distance_matrix_finds(seed):
    rng = np.random.default_rng(seed)
    k = int(rng.integers(0, 60))
    xy = np.round(rng.uniform(-5, 5, (k, 2)), 1)  # rounding makes ties and exact gaps
    if k > 3:
        xy[3] = xy[1] + [0.6, 0.0]  # exactly the gap apart: not an overlap
    assert closest_overlap(xy, 0.6) == _brute(xy, 0.6)


def test_overlapping_start_poses_are_named_as_before():
    arena, robot = mrta_env.ArenaConfig(), mrta_env.RobotConfig()
    poses = [(0.0, 0.0, 0.0), (3.0, 0.0, 0.0), (3.1, 0.0, 0.0), (0.05, 0.0, 0.0)]
    with pytest.raises(ConfigError, match=r"start_poses\[0\] and \[3\] overlap"):
        validate_poses(poses, arena, robot)
    validate_poses(poses[:2], arena, robot)
