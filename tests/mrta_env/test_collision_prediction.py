"""The collision-prediction layer: giving way, head-on and side-by-side rules, stale teammates."""

import dataclasses
import math

import numpy as np
import pytest

from mrta_env.config import ConfigError, ControllerConfig, RadioConfig
from mrta_env.sim.controller import CollisionPrediction

from .controller_common import CTRL, DRIVE, perceive
from .controller_common import twist as _twist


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
