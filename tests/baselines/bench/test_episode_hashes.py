"""``mrta bench episode-hashes``: the same episode gives the same hash, another episode another,
and ``--compare`` fails when a hash moved."""

from __future__ import annotations

import pytest

from baselines.bench import episode_hashes as eh

SMALL = dict(num_robots=3, motion="kinematic", tasks=[
    {"x": 2.0, "y": -6.0, "inspections": 2}, {"x": -3.0, "y": -2.0, "inspections": 3},
    {"x": 4.0, "y": 1.0, "inspections": 1}])


def test_the_same_episode_gives_the_same_hash_and_another_another():
    assert eh.env_hash(**SMALL) == eh.env_hash(**SMALL)
    assert eh.env_hash(**SMALL) != eh.env_hash(**SMALL, kinematic={"speed": 0.4})
    assert eh.env_hash(**SMALL) != eh.env_hash(seed=4, **SMALL, sensors={"gps_noise": 0.01})


def test_compare_fails_when_a_hash_moved(tmp_path, capsys):
    good = tmp_path / "good.txt"
    assert eh.main(["k5x12turn", "--out", str(good)]) == 0
    assert eh.main(["k5x12turn", "--compare", str(good)]) == 0
    bad = tmp_path / "bad.txt"
    bad.write_text("k5x12turn 0000000000000000\n")
    assert eh.main(["k5x12turn", "--compare", str(bad)]) == 1
    assert "1 of 1 hashes moved: k5x12turn" in capsys.readouterr().out


def test_unknown_case_is_named():
    with pytest.raises(SystemExit):
        eh.main(["no_such_case"])
    with pytest.raises(ValueError, match="no_such_case"):
        eh.hashes(["no_such_case"])
