"""The goal-seeking, avoidance and bumper layers alone, and their arbitration."""

import dataclasses

import numpy as np
import pytest

from mrta_env.config import ConfigError, ControllerConfig
from mrta_env.sim.controller import (
    BraitenbergAvoidance,
    BumperReflex,
    GoalSeeking,
    Proposal,
    Subsumption,
)

from .controller_common import ANGLES, CTRL, DRIVE, RANGE, perceive
from .controller_common import twist as _twist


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
        speed_only = dataclasses.replace(CTRL, avoid_goal_turn=False)  # the turn rule below
        new = BraitenbergAvoidance(speed_only, DRIVE, ANGLES)
        old = BraitenbergAvoidance(dataclasses.replace(speed_only, avoid_goal_speed=False),
                                   DRIVE, ANGLES)
        for goal, new_v, old_v in (([-5.0, 0.0], CTRL.avoid_creep * top, 0.95 * top),
                                   ([5.0, 0.0], 0.95 * top, 0.95 * top)):
            p = perceive(np.zeros((1, 3)), ir=ir, goal=[goal])
            (v, w), (v0, w0) = _twist(new.propose(p)), _twist(old.propose(p))
            assert v[0] == pytest.approx(new_v) and v0[0] == pytest.approx(old_v)
            assert w[0] < 0 and w0[0] < 0  # away from the reading either way

    def test_turns_away_at_least_as_fast_as_the_goal_asks(self):
        """A front-right reading at the edge of the beam (activation near 0, so a turn rate
        near 0) while the goal lies behind on the left: avoidance turns left at goal
        seeking's rate (the rule before, ``avoid_goal_turn=False``: barely at all); with
        the goal to the right, toward the reading, avoidance's own turn stands."""
        old = BraitenbergAvoidance(dataclasses.replace(CTRL, avoid_goal_turn=False),
                                   DRIVE, ANGLES)
        ir = [[RANGE, 0.599, RANGE, RANGE]]
        behind_left = perceive(np.zeros((1, 3)), ir=ir, goal=[[-5.0, 3.0]])
        (v, w), w0 = _twist(self.layer.propose(behind_left)), _twist(old.propose(behind_left))[1]
        # goal seeking's turn, 2.5 x the heading error, at the creep speed, scaled into the
        # wheel limit as every layer's twist is
        err = np.arctan2(3.0, -5.0)
        want_v, want_w = DRIVE.feasible(np.array([CTRL.avoid_creep * DRIVE.cfg.max_wheel_speed]),
                                        np.array([CTRL.heading_gain * err]))
        assert 0 < w0[0] < 0.01
        assert w[0] == pytest.approx(want_w[0]) and v[0] == pytest.approx(want_v[0])
        assert w[0] > 100 * w0[0] and v[0] > 0
        right = perceive(np.zeros((1, 3)), ir=ir, goal=[[-5.0, -3.0]])
        assert np.allclose(_twist(self.layer.propose(right)), _twist(old.propose(right)))
        # a tie (a wall straight ahead) keeps its own turn
        tie = perceive(np.zeros((1, 3)), ir=[[0.56, 0.55, RANGE, RANGE]], goal=[[-5.0, 3.0]])
        assert np.allclose(_twist(self.layer.propose(tie)), _twist(old.propose(tie)))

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

    @pytest.mark.parametrize("name", ["bump_flip", "avoid_goal_speed", "avoid_goal_turn"])
    @pytest.mark.parametrize("bad", [None, 1, "yes"])
    def test_switches_must_be_bools(self, name, bad):
        with pytest.raises(ConfigError, match=name):
            ControllerConfig(**{name: bad})

    def test_parked_robots_ignore_bumps(self):
        p = self._layer().propose(perceive(np.zeros((1, 3)), bumpers=[[True, True]],
                                           driving=[False]))
        assert not p.active[0]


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
