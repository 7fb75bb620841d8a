"""``mrta run --video``: frames at uniform simulated time, and the same episode as without."""

from __future__ import annotations

import math

import pytest

import mrta_env
import policies
from baselines.episode import RecordingEnv, run_episode
from mrta_env.render.video import TimedRecorder

WORLD = mrta_env.worlds.path("t06_w00")


def _episode(motion: str, fps: int, record: bool):
    """One greedy episode on a shipped world; with ``record``, the recorder that saw it."""
    allocator = policies.make_allocator("greedy")
    env = policies.make_env(allocator, render_mode="rgb_array", num_robots=5,
                            task_file=str(WORLD), motion=motion)
    recorder = TimedRecorder(lambda s: None, fps=fps)
    target = RecordingEnv(env, recorder) if record else env
    metrics = policies.rollout(target, allocator, seed=3)
    events = [(e.kind, e.robot, e.task, round(e.time, 9)) for e in env.world.events]
    end = env.world.time
    if record:
        target.stop_observing()
        assert env.world.watchers == ()  # nothing watches it any more
    env.close()
    return metrics, events, end, recorder


@pytest.mark.parametrize("motion", ["physics", "kinematic"])
def test_a_video_changes_nothing_in_the_episode(motion):
    plain, plain_events, _, _ = _episode(motion, 10, record=False)
    seen, seen_events, _, recorder = _episode(motion, 10, record=True)
    assert seen == plain and seen_events == plain_events
    assert recorder.seen > 1


@pytest.mark.parametrize("motion, fps", [("physics", 10), ("physics", 4), ("kinematic", 5)])
def test_frames_come_at_uniform_simulated_time(motion, fps):
    metrics, _, end, recorder = _episode(motion, fps, record=True)
    states = recorder.states()
    assert end >= metrics["completion_time"] > 10
    assert len(states) == math.floor(end * fps + 1e-6) + 1  # 0, 1/fps, ..., end
    times = [s.time for s in states]
    assert all(t <= k / fps + 1e-6 for k, t in enumerate(times))  # never from the future
    decisions = len({round(t, 6) for t in times})
    if motion == "physics":  # every control tick observed: each frame's state is new
        assert all(k / fps - t < 0.1 + 1e-6 for k, t in enumerate(times))
        assert decisions == len(states)
    else:  # events only: the state of the last event is held between them
        assert decisions < len(states) / 2


def test_run_episode_writes_the_frames_it_counts(tmp_path):
    image = pytest.importorskip("PIL.Image")
    episode = run_episode("greedy", 5, WORLD, seed=3, video=tmp_path / "ep.gif", fps=2,
                          every=2, motion="kinematic")
    plain = run_episode("greedy", 5, WORLD, seed=3, motion="kinematic")
    assert episode.metrics == plain.metrics and plain.video is None
    expected = math.floor(episode.metrics["completion_time"] * 2 + 1e-6) // 2 + 1
    assert episode.frames == expected
    with image.open(episode.video) as im:  # equal neighbours merge: add up the durations
        total = 0
        for k in range(im.n_frames):
            im.seek(k)
            total += im.info["duration"]
    assert total == expected * 500
