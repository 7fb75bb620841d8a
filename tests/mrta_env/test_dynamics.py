"""The skid-steer model: kinematics, ramps and the drive in pymunk."""

import math

import numpy as np
import pytest

from mrta_env.config import ArenaConfig, RobotConfig
from mrta_env.sim.arena import Arena
from mrta_env.sim.dynamics import SkidSteer, arc_length, icr_setpoints
from mrta_env.sim.robot import Team

CFG = RobotConfig()
DRIVE = SkidSteer(CFG)


def test_wheels_twist_round_trip():
    left, right = np.array([0.2, -0.5, 0.5]), np.array([0.4, 0.5, 0.5])
    v, w = DRIVE.wheels_to_twist(left, right)
    np.testing.assert_allclose(v, [0.3, 0.0, 0.5])
    np.testing.assert_allclose(w, [0.2, 1.0, 0.0] / np.array(CFG.icr_factor * CFG.track_width))
    back = DRIVE.twist_to_wheels(v, w)
    np.testing.assert_allclose(back[0], left)
    np.testing.assert_allclose(back[1], right)


def test_limit_keeps_curvature():
    left, right = DRIVE.limit_wheels(np.array([1.0]), np.array([0.5]))
    assert max(abs(left[0]), abs(right[0])) == pytest.approx(CFG.max_wheel_speed)
    assert right[0] / left[0] == pytest.approx(0.5)


def test_ramp_limits_acceleration():
    v, w = DRIVE.ramp(np.zeros(1), np.zeros(1), np.array([0.5]), np.array([-3.0]), 0.1)
    assert v[0] == pytest.approx(CFG.max_acceleration * 0.1)
    assert w[0] == pytest.approx(-CFG.max_angular_acceleration * 0.1)


def test_icr_setpoints_for_a_left_turn():
    ground, vel, anchor = icr_setpoints(np.array([[1.0, 2.0]]), np.array([0.0]),
                                        np.array([0.5]), np.array([0.25]))
    # radius 2 m, centre to the left (north) of a robot heading east
    np.testing.assert_allclose(ground, [[1.0, 4.0]])
    np.testing.assert_allclose(vel, [[0.0, 0.0]])
    np.testing.assert_allclose(anchor, [[0.0, -2.0]])


def test_arc_length_of_a_half_circle():
    assert arc_length(np.array([2.0]), np.array([math.pi]))[0] == pytest.approx(math.pi)


def _drive(v: float, w: float, seconds: float, heading: float = 0.0):
    """Drive one robot with a ramped twist; returns the team and the integral of the
    commanded forward speed (m) and yaw rate (rad)."""
    arena = Arena(ArenaConfig())
    team = Team(arena, CFG, [(0.0, 0.0, heading)])
    vc, wc = np.zeros(1), np.zeros(1)
    dist = turn = 0.0
    for _ in range(int(round(seconds / 0.1))):
        team.read()
        vc, wc = DRIVE.ramp(vc, wc, np.array([v]), np.array([w]), 0.1)
        team.command(vc, wc)
        dist += float(vc[0]) * 0.1
        turn += float(wc[0]) * 0.1
        for _ in range(6):
            arena.space.step(1 / 60)
    team.read()
    return team, dist, turn


def test_straight_line():
    team, dist, _ = _drive(0.5, 0.0, 10.0, heading=0.3)
    assert dist == pytest.approx(4.9)  # 10 s at 0.5 m/s less the 0.5 s ramp at 1 m/s^2
    assert np.hypot(*team.pos[0]) == pytest.approx(dist, abs=0.02)
    assert math.atan2(team.pos[0, 1], team.pos[0, 0]) == pytest.approx(0.3, abs=1e-3)
    assert team.angle[0] == pytest.approx(0.3, abs=1e-3)
    assert team.vel[0] @ [math.cos(0.3), math.sin(0.3)] == pytest.approx(0.5, abs=1e-3)


def test_spin_in_place():
    left, right = np.array([-CFG.max_wheel_speed]), np.array([CFG.max_wheel_speed])
    v, w = DRIVE.wheels_to_twist(left, right)
    team, _, turn = _drive(float(v[0]), float(w[0]), 3.0)
    assert np.hypot(*team.pos[0]) < 0.01
    assert turn > 7.0  # about 2.56 rad/s for 3 s, less the ramp
    # the gear joint's torque limit lets the body lag the command by a few degrees
    assert team.angle[0] == pytest.approx(turn, abs=0.08)


def test_arc_has_no_sideways_slip():
    team, _, _ = _drive(0.4, 0.4, 4.0)
    heading = np.array([math.cos(team.angle[0]), math.sin(team.angle[0])])
    lateral = team.vel[0] @ np.array([-heading[1], heading[0]])
    assert abs(lateral) < 1e-3
    assert np.hypot(*team.vel[0]) == pytest.approx(0.4, abs=1e-3)
