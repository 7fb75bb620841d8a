"""The broadcast radio: counts, loss, latency."""

import numpy as np
import pytest

from mrta_env import Field, Message, MessageKind
from mrta_env.config import RadioConfig
from mrta_env.sim.messages import ACCEPT, HEADER_BYTES, PERFORMED, TASK
from mrta_env.sim.radio import Radio

OFFER = MessageKind("OFFER", (Field("task", "uint16"), Field("value", "float32")))
ROUTE = MessageKind("ROUTE", (Field("robot", "uint16"),), tail=Field("tasks", "uint16"))


def test_counts_per_robot():
    r = Radio(RadioConfig(), 4)
    alive = np.array([True, True, True, False])
    r.broadcast(OFFER, 0, alive, copies=2)
    c = r.counts
    assert c.sent_messages.tolist() == [2, 0, 0, 0]
    assert c.sent_bytes[0] == 2 * (HEADER_BYTES + 6)
    assert c.received_messages.tolist() == [0, 2, 2, 0]
    assert c.received_bytes[1] == 2 * (HEADER_BYTES + 6)
    assert c.kind("OFFER").tolist() == [2, 0, 0, 0] and c.kind("NEVER").tolist() == [0] * 4


def test_sizes_come_from_the_declared_schemas():
    # the thesis's byte counts (4.4): the system kinds' sizes, and a tail of uint16 ids
    assert (TASK.size(), ACCEPT.size(), PERFORMED.size()) == (15, 6, 7)
    assert ROUTE.size((3, (1, 2, 5))) == HEADER_BYTES + 2 + 1 + 3 * 2
    assert Message("ROUTE", 0, 0.0, (3, (1, 2)), schema=ROUTE).size == 11
    assert ROUTE.check("corobot_0", (np.int64(3), [1, 2])) == (3, (1, 2))
    with pytest.raises(ValueError, match="ROUTE from corobot_0: tasks must be a tuple"):
        ROUTE.check("corobot_0", (3, 4))
    with pytest.raises(ValueError, match="unknown wire type"):
        Field("x", "float16")
    with pytest.raises(ValueError, match="field names repeat"):
        MessageKind("TWICE", (Field("a", "uint8"), Field("a", "uint8")))


def test_unknown_kind_and_sender():
    r = Radio(RadioConfig(), 2)
    with pytest.raises(ValueError, match="declared MessageKind"):
        r.broadcast("GOSSIP", 0, np.ones(2, bool))
    with pytest.raises(ValueError, match="sender 5"):
        r.broadcast(OFFER, 5, np.ones(2, bool))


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
        r.broadcast(ACCEPT, sender, alive, copies=1)
    got = r.counts.received_messages.sum()
    assert got / (50 * 49) == pytest.approx(0.7, abs=0.03)
    r2 = Radio(RadioConfig(loss=0.3), 50)
    r2.reset(np.random.default_rng(0))
    for sender in range(50):
        r2.broadcast(ACCEPT, sender, alive, copies=1)
    assert r2.counts.received_messages.sum() == got
