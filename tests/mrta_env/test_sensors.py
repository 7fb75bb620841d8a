"""IR range sensors, bumpers and GPS."""

import math

import numpy as np
import pytest

from mrta_env.config import ArenaConfig, Obstacle, RobotConfig, SensorConfig
from mrta_env.sim.arena import Arena
from mrta_env.sim.robot import Team
from mrta_env.sim.sensors import Bumpers, Gps, InfraredArray

ROBOT = RobotConfig()


SENSORS, ARENA = SensorConfig(), ArenaConfig()


def _setup(poses, sensors=SENSORS, arena_cfg=ARENA):
    arena = Arena(arena_cfg)
    team = Team(arena, ROBOT, poses)
    return arena, team, InfraredArray(sensors, ROBOT, arena)


def test_ir_reads_a_wall_at_a_known_distance():
    # robot heading east, 0.8 m from the east wall (x = 10): the +60 and -60 degree beams
    # start at the footprint edge and hit the wall after (gap / cos 60) metres
    x = 9.2
    arena, team, ir = _setup([(x, 0.0, 0.0)])
    readings = ir.read(team.pos, team.angle, None)[0]
    start, _ = ir.beams(team.pos, team.angle)
    gap = 10.0 - start[0, 0, 0]
    assert readings[0] == pytest.approx(gap / math.cos(math.pi / 3), abs=1e-6)
    assert readings[1] == pytest.approx(gap / math.cos(math.pi / 3), abs=1e-6)
    assert readings[2] == ir.range and readings[3] == ir.range  # rear beams see nothing


def test_ir_sees_another_robot_and_an_obstacle():
    arena, team, ir = _setup([(0.0, 0.0, 0.0), (0.6, 0.9, 0.0)])
    r = ir.read(team.pos, team.angle, None)
    assert r[0, 0] < ir.range  # front-left beam of robot 0 hits robot 1
    arena_cfg = ArenaConfig(obstacles=(Obstacle(0.0, 1.5, 4.0, 0.5),))
    _, team2, ir2 = _setup([(0.0, 0.0, 0.0)], arena_cfg=arena_cfg)
    r2 = ir2.read(team2.pos, team2.angle, None)[0]
    assert r2[0] < ir2.range and r2[2] < ir2.range  # left beams hit the obstacle


def test_culling_skips_queries_in_open_floor():
    _, team, ir = _setup([(0.0, 0.0, 0.0), (5.0, 5.0, 1.0)])
    r = ir.read(team.pos, team.angle, None)
    assert (r == ir.range).all()
    assert ir.queries == 0


def test_ir_noise_is_seeded_and_bounded():
    sensors = SensorConfig(ir_noise=0.2)
    _, team, ir = _setup([(9.2, 0.0, 0.0)], sensors=sensors)
    a = ir.read(team.pos, team.angle, np.random.default_rng(3))
    b = ir.read(team.pos, team.angle, np.random.default_rng(3))
    assert np.array_equal(a, b)
    assert ((a >= 0) & (a <= ir.range)).all()


def test_bumpers_close_on_front_contact():
    arena, team, _ = _setup([(9.7, 0.0, 0.0)])  # 0.1 m from the east wall
    bumpers = Bumpers(ROBOT, arena.space, team.bodies)
    for _ in range(60):
        team.read()
        team.command(np.array([0.3]), np.array([0.0]))
        arena.space.step(1 / 60)
    team.read()
    pressed = bumpers.read(team.pos, team.angle)
    assert pressed[0].all()


def test_bumpers_open_in_free_space():
    arena, team, _ = _setup([(0.0, 0.0, 0.0)])
    arena.space.step(1 / 60)
    assert not Bumpers(ROBOT, arena.space, team.bodies).read(team.pos, team.angle).any()


def test_gps_noise():
    gps = Gps(SensorConfig(gps_noise=0.1, gps_heading_noise=0.01))
    pos, angle = np.zeros((500, 2)), np.zeros(500)
    out = gps.read(pos, angle, np.random.default_rng(0))
    assert out[:, :2].std() == pytest.approx(0.1, rel=0.1)
    assert out[:, 2].std() == pytest.approx(0.01, rel=0.15)
    exact = Gps(SensorConfig()).read(pos, angle, np.random.default_rng(0))
    assert (exact == 0).all()
