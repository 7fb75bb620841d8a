"""Each subsumption layer alone, and their arbitration."""

import dataclasses
import math

import numpy as np
import pytest

from mrta_env.config import (
    ConfigError,
    ControllerConfig,
    RadioConfig,
    RobotConfig,
    SensorConfig,
)
from mrta_env.sim.controller import (
    BraitenbergAvoidance,
    BumperReflex,
    CollisionPrediction,
    GoalSeeking,
    Perception,
    Proposal,
    Subsumption,
)
from mrta_env.sim.dynamics import SkidSteer

CTRL = ControllerConfig()
DRIVE = SkidSteer(RobotConfig())
ANGLES = np.asarray(SensorConfig().ir_angles)
RANGE = SensorConfig().ir_range


def perceive(pose, *, goal=None, driving=None, goal_dist=None, ir=None, bumpers=None,
             speed=None, known=None, known_time=None, time=0.0, dt=0.1):
    """A Perception of robots at ``pose`` (m, 3); unset fields are neutral (clear IR, no
    contact, standing still, no teammate heard, goal 5 m ahead)."""
    pose = np.asarray(pose, float).reshape(-1, 3)
    m = len(pose)
    goal = pose[:, :2] + [5.0, 0.0] if goal is None else np.asarray(goal, float).reshape(m, 2)
    driving = np.ones(m, bool) if driving is None else np.asarray(driving, bool)
    if goal_dist is None:
        goal_dist = np.where(driving, np.hypot(*(goal - pose[:, :2]).T), np.inf)
    ir = np.full((m, len(ANGLES)), RANGE) if ir is None else np.asarray(ir, float)
    bumpers = np.zeros((m, 2), bool) if bumpers is None else np.asarray(bumpers, bool)
    return Perception(
        time=time, dt=dt, pose=pose, speed=np.zeros(m) if speed is None else np.asarray(
            speed, float), ir=ir.reshape(m, -1), bumpers=bumpers.reshape(m, 2), goal=goal,
        goal_dist=np.asarray(goal_dist, float).reshape(m), driving=driving,
        known_pose=np.zeros((m, m, 5)) if known is None else known,
        known_time=np.full((m, m), -np.inf) if known_time is None else known_time,
        deliveries=0)


def _twist(p: Proposal):
    return p.v, p.w


class TestGoalSeeking:
    layer = GoalSeeking(CTRL, DRIVE)

    def test_goal_ahead_full_speed_straight(self):
        p = self.layer.propose(perceive([[0.0, 0.0, 0.0]], goal=[[5.0, 0.0]]))
        v, w = _twist(p)
        assert v[0] == pytest.approx(DRIVE.cfg.max_wheel_speed)
        assert w[0] == pytest.approx(0.0)

    def test_goal_to_the_left_turns_left(self):
        p = self.layer.propose(perceive([[0.0, 0.0, 0.0]], goal=[[3.0, 3.0]]))
        left, right = DRIVE.twist_to_wheels(p.v, p.w)
        assert right[0] > left[0]  # positive differential right - left veers left

    def test_goal_behind_turns_in_place(self):
        p = self.layer.propose(perceive([[0.0, 0.0, 0.0]], goal=[[-3.0, -0.1]]))
        v, w = _twist(p)
        assert v[0] == pytest.approx(0.0, abs=1e-9)
        assert w[0] < 0  # shorter way round is clockwise

    def test_slows_smoothly_near_the_goal(self):
        poses = np.zeros((3, 3))
        goals = np.array([[2.0, 0], [0.3, 0], [0.1, 0]])
        v, _ = _twist(self.layer.propose(perceive(poses, goal=goals)))
        assert v[0] > v[1] > v[2] > 0

    def test_no_goal_no_proposal(self):
        p = self.layer.propose(perceive(np.zeros((1, 3)), goal=[[5.0, 0.0]], driving=[False]))
        assert not p.active[0] and p.v[0] == 0 and p.w[0] == 0


class TestBraitenberg:
    layer = BraitenbergAvoidance(CTRL, DRIVE, ANGLES)

    def _propose(self, ir, goal_dist=5.0, layer=None):
        layer = self.layer if layer is None else layer
        return layer.propose(perceive(np.zeros((1, 3)), ir=[ir], goal_dist=[goal_dist]))

    NO_CREEP = BraitenbergAvoidance(dataclasses.replace(CTRL, avoid_creep=0.0), DRIVE, ANGLES)

    def test_clear_readings_inactive(self):
        assert not self._propose([RANGE] * 4).active[0]

    def test_obstacle_front_left_turns_right(self):
        p = self._propose([0.2, RANGE, RANGE, RANGE])
        v, w = _twist(p)
        assert p.active[0] and w[0] < 0 and v[0] < DRIVE.cfg.max_wheel_speed

    def test_obstacle_front_right_turns_left(self):
        assert _twist(self._propose([RANGE, 0.2, RANGE, RANGE]))[1][0] > 0

    def test_wall_straight_ahead_turns_right(self):
        v, w = _twist(self._propose([0.3, 0.3, RANGE, RANGE]))
        assert w[0] < 0 and v[0] < DRIVE.cfg.max_wheel_speed

    def test_rear_beams_do_not_steer(self):
        assert not self._propose([RANGE, RANGE, 0.1, 0.1]).active[0]

    def test_obstacle_beyond_the_goal_is_ignored(self):
        assert not self._propose([0.3, 0.3, RANGE, RANGE], goal_dist=0.2).active[0]

    def test_contact_on_one_side_creeps_forward_while_turning_away(self):
        """A teammate touching the front-right beam (reading 0): the robot turns left and
        keeps creeping forward (it cannot turn in place against the contact); with
        ``avoid_creep=0`` it stands, the rule of earlier versions."""
        v, w = _twist(self._propose([RANGE, 0.0, RANGE, RANGE]))
        assert w[0] > 0 and v[0] > 0
        v0, w0 = _twist(self._propose([RANGE, 0.0, RANGE, RANGE], layer=self.NO_CREEP))
        assert w0[0] > 0 and v0[0] == 0.0

    def test_contact_straight_ahead_stops(self):
        """Both front sides at contact (a wall ahead): no creeping into it."""
        v, w = _twist(self._propose([0.0, 0.0, RANGE, RANGE]))
        assert v[0] == 0.0 and w[0] < 0

    def test_far_obstacle_slows_less_than_the_creep_floor(self):
        """The floor only lifts speeds below it: a distant obstacle slows the robot as
        before."""
        v, _ = _twist(self._propose([RANGE, 0.55, RANGE, RANGE]))
        v0, _ = _twist(self._propose([RANGE, 0.55, RANGE, RANGE], layer=self.NO_CREEP))
        assert v[0] == v0[0] > CTRL.avoid_creep * DRIVE.cfg.max_wheel_speed

    def test_faint_reading_on_one_side_turns_away_from_it(self):
        """A faint front-right reading alone (activation below ``avoid_tie``) is no wall
        ahead: the robot turns left, away from it. Under ``avoid_tie_rule="difference"`` (the
        rule of earlier versions) it counted as a tie and turned the robot right, into it."""
        for ir, away in (([RANGE, 0.55, RANGE, RANGE], 1.0), ([0.55, RANGE, RANGE, RANGE], -1.0)):
            _, w = _twist(self._propose(ir))
            assert away * w[0] > 0
        old = BraitenbergAvoidance(dataclasses.replace(CTRL, avoid_tie_rule="difference"),
                                   DRIVE, ANGLES)
        _, w = _twist(self._propose([RANGE, 0.55, RANGE, RANGE], layer=old))
        assert w[0] < 0

    def test_no_faster_than_the_goal_asks(self):
        """A faint front-left reading while the goal lies behind: the robot turns away from
        the reading at the creep floor instead of running on at nearly full speed (the rule
        before, ``avoid_goal_speed=False``); with the goal ahead nothing changes."""
        top = DRIVE.cfg.max_wheel_speed
        ir = [[0.57, RANGE, RANGE, RANGE]]
        old = BraitenbergAvoidance(dataclasses.replace(CTRL, avoid_goal_speed=False),
                                   DRIVE, ANGLES)
        for goal, new_v, old_v in (([-5.0, 0.0], CTRL.avoid_creep * top, 0.95 * top),
                                   ([5.0, 0.0], 0.95 * top, 0.95 * top)):
            p = perceive(np.zeros((1, 3)), ir=ir, goal=[goal])
            (v, w), (v0, w0) = _twist(self.layer.propose(p)), _twist(old.propose(p))
            assert v[0] == pytest.approx(new_v) and v0[0] == pytest.approx(old_v)
            assert w[0] < 0 and w0[0] < 0  # away from the reading either way

    def test_faint_equal_readings_on_both_sides_are_a_wall_ahead(self):
        v, w = _twist(self._propose([0.56, 0.55, RANGE, RANGE]))
        assert w[0] < 0 and v[0] < DRIVE.cfg.max_wheel_speed

    @pytest.mark.parametrize("bad", ["both", "", None, 1])
    def test_avoid_tie_rule_must_be_known(self, bad):
        with pytest.raises(ConfigError, match="avoid_tie_rule"):
            ControllerConfig(avoid_tie_rule=bad)

    @pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan"), "0.2", True])
    def test_avoid_creep_must_be_a_fraction(self, bad):
        with pytest.raises(ConfigError, match="avoid_creep"):
            ControllerConfig(avoid_creep=bad)


class TestBumperReflex:
    def _layer(self):
        layer = BumperReflex(CTRL, DRIVE, ANGLES)
        layer.reset(1)
        return layer

    def test_left_bumper_backs_off_for_the_backoff_time(self):
        layer = self._layer()
        clear = np.full((1, 4), RANGE)
        p = layer.propose(perceive(np.zeros((1, 3)), bumpers=[[True, False]], ir=clear))
        v, w = _twist(p)
        assert p.active[0] and v[0] < 0 and w[0] < 0  # reverse, front swings right
        steps = 0
        while layer.propose(perceive(np.zeros((1, 3)), ir=clear)).active[0]:
            steps += 1
        assert steps == round(CTRL.bump_backoff / 0.1) - 1

    def test_right_bumper_turns_the_other_way(self):
        p = self._layer().propose(perceive(np.zeros((1, 3)), bumpers=[[False, True]]))
        assert _twist(p)[1][0] > 0

    def test_blocked_behind_only_turns(self):
        ir = np.array([[RANGE, RANGE, 0.1, RANGE]])
        p = self._layer().propose(perceive(np.zeros((1, 3)), bumpers=[[True, True]], ir=ir))
        v, w = _twist(p)
        assert v[0] == pytest.approx(0.0) and w[0] != 0

    def test_a_lasting_contact_flips_the_turn(self):
        """A left bumper closed without a break: clockwise for one back-off, then
        counter-clockwise for the next, then clockwise again (a corner against a wall blocks
        one of the two); ``bump_flip=False``, the rule before, always turns clockwise."""
        per_period = round(CTRL.bump_backoff / 0.1)
        for flip, expected in ((True, [-1, 1, -1]), (False, [-1, -1, -1])):
            layer = BumperReflex(dataclasses.replace(CTRL, bump_flip=flip), DRIVE, ANGLES)
            layer.reset(1)
            signs = []
            for _ in range(3):
                for _ in range(per_period):
                    p = layer.propose(perceive(np.zeros((1, 3)), bumpers=[[True, False]]))
                signs.append(int(np.sign(_twist(p)[1][0])))
            assert signs == expected, flip

    def test_a_new_contact_turns_away_from_the_bumped_side_again(self):
        layer = self._layer()
        for _ in range(round(CTRL.bump_backoff / 0.1) + 1):  # into the flipped period
            layer.propose(perceive(np.zeros((1, 3)), bumpers=[[True, False]]))
        layer.propose(perceive(np.zeros((1, 3))))  # the contact breaks
        p = layer.propose(perceive(np.zeros((1, 3)), bumpers=[[True, False]]))
        assert _twist(p)[1][0] < 0

    @pytest.mark.parametrize("name", ["bump_flip", "avoid_goal_speed"])
    @pytest.mark.parametrize("bad", [None, 1, "yes"])
    def test_switches_must_be_bools(self, name, bad):
        with pytest.raises(ConfigError, match=name):
            ControllerConfig(**{name: bad})

    def test_parked_robots_ignore_bumps(self):
        p = self._layer().propose(perceive(np.zeros((1, 3)), bumpers=[[True, True]],
                                           driving=[False]))
        assert not p.active[0]


class TestCollisionPrediction:
    layer = CollisionPrediction(CTRL, DRIVE)

    def _run(self, poses, speeds, goal_dist=10.0, goal=(50.0, 50.0)):
        m = len(poses)
        known = np.zeros((m, m, 5))
        for i in range(m):
            for j in range(m):
                known[i, j] = [*poses[j], speeds[j], 0.0]
        known_time = np.zeros((m, m))
        self.layer.reset()
        return self.layer.propose(perceive(poses, speed=speeds, known=known,
                                           known_time=known_time, goal=np.tile(goal, (m, 1)),
                                           goal_dist=np.full(m, goal_dist)))

    def test_crossing_paths_later_robot_gives_way(self):
        # paths cross at (1.5, 0): robot 0 gets there in 3 s, robot 1 in 2.4 s
        p = self._run([(0.0, 0.0, 0.0), (1.5, -1.2, math.pi / 2)], [0.5, 0.5])
        assert p.active[0] and not p.active[1]

    def test_far_apart_in_time_no_action(self):
        p = self._run([(0.0, 0.0, 0.0), (2.0, -2.9, math.pi / 2)], [0.5, 0.1])
        assert not p.active.any()

    def test_head_on_both_keep_right(self):
        p = self._run([(0.0, 0.0, 0.0), (1.5, 0.0, math.pi)], [0.5, 0.5])
        assert p.active.all()
        w = _twist(p)[1]
        assert (w < 0).all()

    def test_tilted_head_on_both_keep_right(self):
        # measured in physics (15 robots, t12_w06): two robots exchanging tasks 4.6 m apart,
        # headings tilted towards their goals. In its own frame robot 0 sees robot 1 on its
        # right and robot 1 sees robot 0 on its left, so under the old rule both turned north
        # and drifted along together; in the shared frame both keep right
        poses = [(0.0, 0.0, 0.33), (1.57, 0.21, 2.94)]
        p = self._run(poses, [0.5, 0.5])
        assert p.active.all()
        assert (_twist(p)[1] < 0).all()
        old = CollisionPrediction(dataclasses.replace(CTRL, head_on_frame="own"), DRIVE)
        layer, self.layer = self.layer, old
        try:
            q = self._run(poses, [0.5, 0.5])
        finally:
            self.layer = layer
        assert q.active.all()
        assert q.w[0] > 0 > q.w[1]  # the old rule: robot 0 veers left, robot 1 right

    def test_head_on_frame_leaves_a_parked_teammate_to_the_own_frame(self):
        # a teammate standing still is not oncoming: steer away from its side as before
        p = self._run([(0.0, 0.0, 0.3), (1.0, 0.45, 0.0)], [0.5, 0.0])
        assert p.active[0] and _twist(p)[1][0] < 0  # it is on my left: steer right

    def test_head_on_frame_is_validated(self):
        with pytest.raises(ConfigError, match="head_on_frame"):
            ControllerConfig(head_on_frame="left")

    def test_parked_teammate_on_the_path_is_avoided(self):
        p = self._run([(0.0, 0.0, 0.0), (1.0, 0.1, 0.0)], [0.5, 0.0])
        assert p.active[0]
        assert _twist(p)[1][0] < 0  # teammate slightly left: steer right

    def test_teammate_beyond_the_goal_ignored(self):
        p = self._run([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)], [0.5, 0.0], goal_dist=0.5)
        assert not p.active[0]

    def test_teammate_parked_at_the_goal_is_left_to_the_bumpers(self):
        p = self._run([(0.0, 0.0, 0.0), (1.0, 0.1, 0.0)], [0.5, 0.0], goal=(1.2, 0.0))
        assert not p.active[0]

    def test_side_by_side_the_higher_index_waits(self):
        # two robots 0.4 m apart, driving south-east side by side: robot 1 stops
        p = self._run([(0.0, 0.0, -0.8), (0.29, 0.28, -0.9)], [0.1, 0.1])
        assert p.active[1] and p.v[1] == 0 and p.w[1] == 0
        assert not (p.active[0] and p.v[0] == 0 and p.w[0] == 0)

    def test_side_by_side_but_opposite_directions_no_wait(self):
        p = self._run([(0.0, 0.0, 0.0), (0.0, 0.4, np.pi)], [0.3, 0.3])
        assert not ((p.v == 0) & (p.w == 0) & p.active).any()

    def test_a_stale_teammate_is_left_out(self):
        # a teammate parked on my path, last heard 3 s ago (it retired or failed): not
        # predicted any more under the default limit of 2 s (four pose periods of 0.5 s);
        # the old rule (inf) still steers around its last pose
        poses = [(0.0, 0.0, 0.0), (1.0, 0.1, 0.0)]
        known = np.array([[[*poses[j], 0.0, 0.0] for j in range(2)] for _ in range(2)])
        sent = np.full((2, 2), 7.0)
        assert CollisionPrediction(CTRL, DRIVE).max_age == 2.0
        for age_limit, expect in ((None, False), (2.5, False), (math.inf, True)):
            layer = CollisionPrediction(dataclasses.replace(CTRL, predict_max_age=age_limit),
                                        DRIVE)
            p = layer.propose(perceive(poses, speed=[0.5, 0.0], known=known, known_time=sent,
                                       time=10.0, goal=[[50.0, 50.0]] * 2))
            assert p.active[0] == expect
        fresh = CollisionPrediction(CTRL, DRIVE).propose(perceive(
            poses, speed=[0.5, 0.0], known=known, known_time=np.full((2, 2), 8.5), time=10.0,
            goal=[[50.0, 50.0]] * 2))
        assert fresh.active[0]  # heard 1.5 s ago: still avoided

    def test_a_stale_nearer_teammate_does_not_hide_a_fresh_one(self):
        # teammate 1 (last heard 5 s ago) is nearest; teammate 2, heard now, is on my path
        poses = [(0.0, 0.0, 0.0), (0.5, -0.6, 0.0), (1.2, 0.1, 0.0)]
        known = np.array([[[*poses[j], 0.0, 0.0] for j in range(3)] for _ in range(3)])
        sent = np.tile([10.0, 5.0, 10.0], (3, 1))
        p = CollisionPrediction(CTRL, DRIVE).propose(perceive(
            poses, speed=[0.5, 0.0, 0.0], known=known, known_time=sent, time=10.0,
            goal=[[50.0, 50.0]] * 3, driving=[True, False, False]))
        assert p.active[0] and p.w[0] < 0  # teammate 2 slightly left: steer right
        old = CollisionPrediction(dataclasses.replace(CTRL, predict_max_age=math.inf), DRIVE)
        q = old.propose(perceive(
            poses, speed=[0.5, 0.0, 0.0], known=known, known_time=sent, time=10.0,
            goal=[[50.0, 50.0]] * 3, driving=[True, False, False]))
        assert q.active[0] and q.w[0] > 0  # the old rule: away from the stale one, leftwards

    @pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "2", True])
    def test_predict_max_age_is_validated(self, bad):
        with pytest.raises(ConfigError, match="predict_max_age"):
            ControllerConfig(predict_max_age=bad)

    def test_the_default_age_limit_follows_the_radio(self):
        # slower broadcasts or a later delivery must not hide live teammates: a teammate
        # heard 2.5 s ago, broadcasting every 3 s, is still on my path
        slow = RadioConfig(pose_period=3.0)
        assert CollisionPrediction(CTRL, DRIVE, slow).max_age == 12.0
        assert CollisionPrediction(CTRL, DRIVE, RadioConfig(latency=1.0)).max_age == 3.0
        poses = [(0.0, 0.0, 0.0), (1.0, 0.1, 0.0)]
        known = np.array([[[*poses[j], 0.0, 0.0] for j in range(2)] for _ in range(2)])
        p = CollisionPrediction(CTRL, DRIVE, slow).propose(perceive(
            poses, speed=[0.5, 0.0], known=known, known_time=np.full((2, 2), 7.5), time=10.0,
            goal=[[50.0, 50.0]] * 2))
        assert p.active[0]

    def test_nobody_close(self):
        p = self._run([(0.0, 0.0, 0.0), (8.0, 8.0, 0.0)], [0.5, 0.5])
        assert not p.active.any()


class _Named:
    def __init__(self, name):
        self.name = name

    def propose(self, p):  # pragma: no cover - the arbiter never calls it
        raise AssertionError


def test_arbiter_priority_and_names():
    m = 4
    goal = Proposal(np.full(m, 0.1), np.full(m, 0.1), np.array([True, True, True, True]))
    avoid = Proposal(np.full(m, 0.2), np.full(m, 0.2), np.array([False, True, True, True]))
    predict = Proposal(np.full(m, 0.3), np.full(m, 0.3), np.array([False, False, True, True]))
    bump = Proposal(np.full(m, -0.4), np.full(m, 0.4), np.array([False, False, False, True]))
    arbiter = Subsumption([_Named(n) for n in ("goal", "avoid", "predict", "bump")])
    assert arbiter.names == ("stop", "goal", "avoid", "predict", "bump")
    v, w, layer = arbiter.combine([goal, avoid, predict, bump])
    np.testing.assert_allclose(v, [0.1, 0.2, 0.3, -0.4])
    np.testing.assert_array_equal(layer, [1, 2, 3, 4])
    idle = Proposal.idle(m)
    v, _, layer = arbiter.combine([idle, idle, idle, idle])
    assert (v == 0).all() and (layer == 0).all()
    with pytest.raises(ValueError, match="expected 4 proposals"):
        arbiter.combine([idle])


def test_arbiter_rejects_duplicate_or_reserved_names():
    with pytest.raises(ValueError, match="distinct"):
        Subsumption([_Named("goal"), _Named("goal")])
    with pytest.raises(ValueError, match="stop"):
        Subsumption([_Named("stop")])


def test_the_pilot_names_its_layers_in_priority_order():
    from mrta_env.config import make_config
    from mrta_env.sim.controller import Pilot

    cfg = make_config(tasks=[{"x": 0.0, "y": 0.0, "inspections": 1}])
    assert Pilot(cfg, DRIVE).layer_names == ("stop", "goal", "avoid", "predict", "bump")

