"""The broadcast radio: counts, loss, latency."""

import numpy as np
import pytest

from mrta_env.config import RadioConfig
from mrta_env.sim.radio import MESSAGE_BYTES, Radio


def test_counts_per_robot():
    r = Radio(RadioConfig(), 4)
    alive = np.array([True, True, True, False])
    r.broadcast("BID", 0, alive, copies=2)
    c = r.counts
    assert c.sent_messages.tolist() == [2, 0, 0, 0]
    assert c.sent_bytes[0] == 2 * MESSAGE_BYTES["BID"]
    assert c.received_messages.tolist() == [0, 2, 2, 0]
    assert c.received_bytes[1] == 2 * MESSAGE_BYTES["BID"]


def test_unknown_kind_and_sender():
    r = Radio(RadioConfig(), 2)
    with pytest.raises(ValueError, match="unknown message kind 'GOSSIP'"):
        r.broadcast("GOSSIP", 0, np.ones(2, bool))
    with pytest.raises(ValueError, match="sender 5"):
        r.broadcast("BID", 5, np.ones(2, bool))


def test_pose_broadcast_and_latency():
    r = Radio(RadioConfig(latency=0.25), 2)
    poses = np.array([[1.0, 2.0, 0.0, 0.5, 0.0, -1], [3.0, 4.0, 1.0, 0.0, 0.0, -1]])
    r.broadcast_poses(1.0, np.array([0, 1]), poses, np.ones(2, bool))
    assert np.isinf(r.known_time).all()
    r.deliver_due(1.2)
    assert np.isinf(r.known_time).all()
    r.deliver_due(1.25)
    assert r.known_pose[1, 0, :2].tolist() == [1.0, 2.0]
    assert r.known_time[1, 0] == 1.0 and np.isinf(r.known_time[0, 0])


def test_loss_rate_is_seeded_and_about_right():
    r = Radio(RadioConfig(loss=0.3), 50)
    r.reset(np.random.default_rng(0))
    alive = np.ones(50, bool)
    for sender in range(50):
        r.broadcast("ACCEPT", sender, alive, copies=1)
    got = r.counts.received_messages.sum()
    assert got / (50 * 49) == pytest.approx(0.7, abs=0.03)
    r2 = Radio(RadioConfig(loss=0.3), 50)
    r2.reset(np.random.default_rng(0))
    for sender in range(50):
        r2.broadcast("ACCEPT", sender, alive, copies=1)
    assert r2.counts.received_messages.sum() == got
