"""Rendering (rgb_array and human) and episode video files."""

import os

os.environ["SDL_VIDEODRIVER"] = "dummy"

import dataclasses  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from pettingzoo.test import render_test  # noqa: E402
from pettingzoo.utils.conversions import parallel_to_aec  # noqa: E402

import mrta_env  # noqa: E402
from mrta_env import Status  # noqa: E402
from mrta_env.render import palette  # noqa: E402
from mrta_env.render import renderer as renderer_module  # noqa: E402
from mrta_env.render.renderer import (  # noqa: E402
    BEAM_HIT,
    FLOOR,
    LAYER_COLOURS,
    STATUS_COLOURS,
    TASK_DONE,
    TASK_HELD,
    TASK_WAITING,
    Renderer,
)
from mrta_env.render.video import EpisodeRecorder, TimedRecorder, save_video  # noqa: E402

WORLD = mrta_env.worlds.path("t06_w00")
# Tasks and robots off the metre grid lines and away from the HUD corners.
TASKS = [{"x": 3.5, "y": 2.5, "inspections": 2}, {"x": -5.5, "y": -2.5, "inspections": 1}]
POSES = [(2.3, -3.3, 0.0), (-4.3, 4.7, math.pi / 2)]


def _env(render_mode="rgb_array", **kw):
    config = {"num_robots": 2, "tasks": TASKS, "start_poses": POSES, **kw}
    env = mrta_env.parallel_env(render_mode=render_mode, **config)
    env.reset(seed=0)
    return env


def _state(env, **changes):
    return dataclasses.replace(env.world.render_state(), **changes)


def _board(state, **changes):
    """``state`` with its board view's fields replaced."""
    return dataclasses.replace(state, board=dataclasses.replace(state.board, **changes))


def _at(frame, renderer, xy):
    """The frame's colour at world point ``xy`` (m)."""
    px, py = np.round(renderer.world_to_pixel(np.asarray(xy, dtype=float))).astype(int)
    return tuple(int(c) for c in frame[py, px])


def _behind(pose, d=0.12):
    """A point ``d`` m behind a robot's centre: on its body, clear of the heading mark."""
    x, y, heading = pose
    return (x - d * math.cos(heading), y - d * math.sin(heading))


# ----------------------------------------------------------------- rgb_array
def test_rgb_array_is_uint8_hxwx3_with_the_arenas_aspect():
    env = _env()
    frame = env.render()
    top = Renderer(env.config).viewport.top  # the header band above the arena
    assert 40 < top < 120 and Renderer(env.config, hud=False).viewport.top == 0
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape == (720 + top, 720, 3)
    wide = _env(arena={"width": 30.0, "height": 10.0}, tasks=[TASKS[1]],
                start_poses=[(2.3, -3.3, 0.0), (-4.3, 3.7, 0.0)])
    frame = wide.render()
    h, w, _ = frame.shape
    top = Renderer(wide.config).viewport.top
    assert w == 720 and w / (h - top) == pytest.approx(3.0, rel=0.05)


def test_frame_is_not_blank_and_shows_robots_and_tasks():
    env = _env()
    frame = env.render()
    colours = {tuple(c) for c in frame.reshape(-1, 3)[::7].tolist()}
    assert len(colours) > 20
    floor_share = np.all(frame == FLOOR, axis=-1).mean()
    assert 0.3 < floor_share < 0.99
    assert np.all(frame == STATUS_COLOURS[Status.FREE], axis=-1).sum() > 30
    assert np.all(frame == TASK_WAITING, axis=-1).sum() > 10


def test_env_render_matches_the_renderer_on_the_world_state():
    env = _env()
    direct = Renderer(env.config).render(env.world.render_state())
    assert np.array_equal(env.render(), direct)


def test_world_to_pixel_maps_the_floor_corners_and_flips_y():
    for arena in ({"width": 20.0, "height": 20.0}, {"width": 30.0, "height": 10.0}):
        env = _env(arena=arena, tasks=[TASKS[1]], start_poses=[(0, 0, 0), (1, 1, 0)])
        r = Renderer(env.config)
        hx, hy = arena["width"] / 2, arena["height"] / 2
        m, top = r.viewport.margin, r.viewport.top
        h, w, _ = r.shape
        corners = r.world_to_pixel(np.array([[-hx, hy], [hx, -hy], [0.0, 0.0]]))
        assert corners[0] == pytest.approx([m, top + m], abs=1)
        assert corners[1] == pytest.approx([w - m, h - m], abs=1)
        assert corners[2] == pytest.approx([w / 2, top + (h - top) / 2], abs=1)


@pytest.mark.parametrize("arena", [{"width": 20.0, "height": 20.0},
                                   {"width": 30.0, "height": 10.0}])
def test_a_robot_paints_its_status_colour_where_the_transform_puts_it(arena):
    env = _env(arena=arena, tasks=[TASKS[1]])
    r = Renderer(env.config)
    frame = r.render(env.world.render_state())
    free = STATUS_COLOURS[Status.FREE]
    for pose in POSES:
        assert _at(frame, r, _behind(pose)) == free
        # 0.6 m away, beside the robot (clear of its beams and label), is bare floor
        x, y, heading = pose
        side = (x + 0.6 * math.sin(heading), y - 0.6 * math.cos(heading))
        assert _at(frame, r, side) == FLOOR


def test_frame_changes_when_a_robot_moves():
    env = _env(decision_mode="fixed", fixed_period=1.0)
    r = Renderer(env.config)
    before = r.render(env.world.render_state())
    pos0 = env.world.render_state().pos.copy()
    env.step({"corobot_0": 1, "corobot_1": 0})  # robot 0 claims task 0 and drives for 1 s
    after_state = env.world.render_state()
    assert np.hypot(*(after_state.pos[0] - pos0[0])) > 0.05
    after = r.render(after_state)
    assert not np.array_equal(before, after)
    assert _at(after, r, _behind((*after_state.pos[0], after_state.angle[0]))) == \
        STATUS_COLOURS[Status.ASSIGNED]
    # moved by hand: the old spot turns back to floor, the new spot takes the colour
    env2 = _env()
    state = env2.world.render_state()
    new_pos = state.pos.copy()
    new_pos[0] = (6.3, -6.3)
    moved = r.render(dataclasses.replace(state, pos=new_pos))
    assert _at(moved, r, _behind(POSES[0])) == FLOOR
    assert _at(moved, r, _behind((6.3, -6.3, 0.0))) == STATUS_COLOURS[Status.FREE]


def test_status_and_task_state_colours():
    env = _env()
    r = Renderer(env.config)
    state = env.world.render_state()
    status = np.array([Status.RETIRED, Status.INSPECTING])
    frame = r.render(_board(state, status=status))
    assert _at(frame, r, _behind(POSES[0])) == STATUS_COLOURS[Status.RETIRED]
    assert _at(frame, r, _behind(POSES[1])) == STATUS_COLOURS[Status.INSPECTING]
    # task 0 held, task 1 complete; then task 0 not yet arrived (hidden)
    edge = state.inspection_radius * 0.85  # inside the disc, clear of the number
    t0 = (TASKS[0]["x"] - edge, TASKS[0]["y"])
    t1 = (TASKS[1]["x"] - edge, TASKS[1]["y"])
    tints = Renderer(env.config, hud=False)
    frame = tints.render(_board(state, assigned=np.array([0, -1]),
                                complete=np.array([False, True]),
                                on_board=np.array([True, False])))
    held, done = _at(frame, tints, t0), _at(frame, tints, t1)
    assert np.argmax(held) == np.argmax(TASK_HELD) and held != FLOOR
    assert max(done) - min(done) < 8 and done != FLOOR and TASK_DONE != FLOOR
    frame = tints.render(_board(state, on_board=np.array([False, True])))
    assert _at(frame, tints, t0) == FLOOR


def test_tasks_at_the_top_wall_never_touch_the_header_band():
    # the same counts with the tasks in mid-floor or right under the top wall (y = 9.5 m)
    top_tasks = [{"x": -8.5, "y": 9.5, "inspections": 2}, {"x": 8.5, "y": 9.5,
                                                          "inspections": 1}]
    low, high = _env(), _env(tasks=top_tasks)
    r = Renderer(low.config)
    a, b = r.render(low.world.render_state()), r.render(high.world.render_state())
    band = r.viewport.top
    np.testing.assert_array_equal(a[:band], b[:band])
    for task in top_tasks:  # the whole disc is drawn, its top edge included
        x, y = task["x"], task["y"] + 0.85 * low.config.inspection.radius
        assert _at(b, r, (x, y)) != FLOOR and _at(a, r, (x, y)) == FLOOR


def test_held_tasks_and_robots_on_their_way_have_distinct_colours():
    legend = [STATUS_COLOURS[s] for s in Status] + [TASK_WAITING, TASK_HELD, TASK_DONE]
    far = np.linalg.norm(np.subtract(TASK_HELD, STATUS_COLOURS[Status.ASSIGNED]))
    assert far > 120
    assert len(set(legend)) == len(legend)


def test_scale_bar_is_as_long_as_its_label_says():
    env = _env()
    r = Renderer(env.config)
    frame = r.render(env.world.render_state())
    ink = np.all(frame[:r.viewport.top] == (55, 58, 68), axis=-1).astype(int)
    edges = [np.diff(np.r_[0, row, 0]) for row in ink]  # +1 where a run starts, -1 after
    longest = max((np.flatnonzero(e < 0) - np.flatnonzero(e > 0)).max(initial=0)
                  for e in edges)
    # 2 m: the longest 1-2-5 bar that fits between the panels, as its label says
    assert longest == pytest.approx(2.0 * r.viewport.scale, abs=2)
    assert Renderer(env.config, hud=False).viewport.top == 0  # no band, no bar


def test_narrow_arenas_wrap_the_band_inside_the_picture():
    env = _env(arena={"width": 8.0, "height": 24.0}, tasks=[{"x": 1.0, "y": 5.0, "inspections": 1}],
               start_poses=[(2.3, -3.3, 0.0), (-2.3, 4.7, 0.0)])
    r = Renderer(env.config)
    frame = r.render(env.world.render_state())
    band = frame[:r.viewport.top]
    assert r.viewport.top > 150 and frame.shape[1] == r.viewport.width < 300
    # the panels' white reaches neither side edge: nothing is cut off
    white = np.all(band == (255, 255, 255), axis=-1)
    assert white.any() and not white[:, :3].any() and not white[:, -3:].any()


def test_twenty_robot_frame_renders_in_a_few_milliseconds():
    env = mrta_env.parallel_env(render_mode="rgb_array", num_robots=20,
                                task_file=str(WORLD))
    env.reset(seed=0)
    r = Renderer(env.config)
    state = env.world.render_state()
    r.render(state)
    t0 = time.perf_counter()
    for _ in range(10):
        r.render(state)
    assert (time.perf_counter() - t0) / 10 < 0.05  # typically ~2 ms; generous for CI


def test_unknown_render_mode_is_refused():
    with pytest.raises(ValueError, match="ansi"):
        Renderer(_env().config, mode="ansi")


# ----------------------------------------------------------------- human
def test_human_mode_returns_none_under_the_dummy_driver():
    env = _env(render_mode="human")
    assert env.render() is None
    r = Renderer(env.config, mode="human", fps=1000)
    assert r.render(env.world.render_state()) is None
    r.close()
    r.close()
    env.close()


def test_pettingzoo_render_test():
    def env_fn(render_mode=None):
        return parallel_to_aec(mrta_env.parallel_env(render_mode=render_mode, num_robots=5,
                                                     task_file=str(WORLD)))

    render_test(env_fn)


# ----------------------------------------------------------------- video
def _frames(n=3, size=160):
    """``n`` distinct small frames of a robot driving east."""
    env = _env()
    r = Renderer(env.config, size=size)
    state = env.world.render_state()
    out = []
    for k in range(n):
        pos = state.pos.copy()
        pos[0] = (-6.0 + 4.0 * k, 0.3)
        out.append(r.render(dataclasses.replace(state, pos=pos)))
    return out


def test_gif_round_trips_frame_count_size_and_timing(tmp_path):
    image = pytest.importorskip("PIL.Image")
    frames = _frames(3)
    path = save_video(frames, tmp_path / "sub" / "ep.gif", fps=10)
    assert path == tmp_path / "sub" / "ep.gif"
    assert [p.name for p in path.parent.iterdir()] == ["ep.gif"]  # no temporary left
    with image.open(path) as im:
        assert im.n_frames == 3
        assert im.size == (frames[0].shape[1], frames[0].shape[0])
        assert im.info["duration"] == 100
        first = np.asarray(im.convert("RGB"))
    assert np.abs(first.astype(int) - frames[0].astype(int)).mean() < 3


def test_mp4_writes_a_playable_file(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    imageio = pytest.importorskip("imageio.v2")
    frames = [f[:-1, :-3] for f in _frames(4)]  # odd sizes are padded to even
    path = save_video(frames, tmp_path / "ep.mp4", fps=5)
    assert path.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["ep.mp4"]
    with imageio.get_reader(path) as reader:
        read = [f for f in reader]
    assert len(read) == 4
    h, w = frames[0].shape[:2]
    assert read[0].shape[:2] == (h + h % 2, w + w % 2)


def test_unknown_suffix_is_a_value_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match=r"\.avi"):
        save_video(_frames(1), tmp_path / "ep.avi")
    assert not list(tmp_path.iterdir())


def test_bad_frames_are_refused(tmp_path):
    good = _frames(1)[0]
    with pytest.raises(ValueError, match="no frames"):
        save_video([], tmp_path / "a.gif")
    with pytest.raises(ValueError, match="uint8"):
        save_video([good.astype(float)], tmp_path / "a.gif")
    with pytest.raises(ValueError, match="same size"):
        save_video([good, good[:10]], tmp_path / "a.gif")


def test_missing_pillow_names_the_video_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "PIL", None)
    monkeypatch.setitem(sys.modules, "PIL.Image", None)
    with pytest.raises(ImportError, match=r"pip install -e '\.\[video\]'"):
        save_video(_frames(1), tmp_path / "ep.gif")
    assert not list(tmp_path.iterdir())


def test_episode_recorder_keeps_every_kth_frame_and_saves(tmp_path):
    pytest.importorskip("PIL.Image")
    env = mrta_env.parallel_env(render_mode="rgb_array", num_robots=5, task_file=str(WORLD),
                                decision_mode="fixed", fixed_period=1.0)
    record = EpisodeRecorder(env, every=3)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    kept = [record.capture()]
    for _ in range(7):
        obs, *_ = env.step({a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"])))
                            for a in env.agents})
        kept.append(record.capture())
    assert kept == [k % 3 == 0 for k in range(8)]
    assert len(record.frames) == 3 and record.frames[0].shape == env.render().shape
    path = record.save(tmp_path / "ep.gif")
    assert path.is_file() and path.stat().st_size > 0
    record.clear()
    assert record.frames == [] and record.capture()


def test_episode_recorder_needs_rgb_array():
    with pytest.raises(ValueError, match="rgb_array"):
        EpisodeRecorder(_env(render_mode=None))
    with pytest.raises(ValueError, match="every"):
        EpisodeRecorder(_env(), every=0)


def test_human_mode_without_a_display_falls_back_to_the_dummy_driver(monkeypatch):
    """Headless Linux: the window is SDL's dummy driver. A probe (build, reset, render one
    frame, as Gymnasium's check_env does for every render mode) says nothing; the first step
    of a human-mode episode warns, once."""
    if not sys.platform.startswith("linux"):
        pytest.skip("the fallback is for headless Linux")
    monkeypatch.delenv("SDL_VIDEODRIVER")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(renderer_module, "_DUMMY_BY_US", False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = _env(render_mode="human")  # reset draws the first frame
        assert env.render() is None
    assert os.environ["SDL_VIDEODRIVER"] == "dummy"
    with pytest.warns(RuntimeWarning, match="no display found.*dummy"):
        env.step({})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.step({})  # once per env
    env.close()


# ----------------------------------------------------------------- uniform simulated time
def _at_time(state, t):
    return dataclasses.replace(state, board=dataclasses.replace(state.board, time=t))


def test_timed_recorder_holds_the_latest_state_at_each_uniform_time():
    state = _env().world.render_state()
    seen = [_at_time(state, t) for t in (0.0, 0.35, 0.4, 1.0)]
    record = TimedRecorder(lambda s: None, fps=10)
    for s in seen:
        record.see(s)
    shown = record.states()
    assert len(shown) == 11  # 0.0, 0.1, ..., 1.0 s
    # frame k shows the latest state at or before k / 10 s; 0.35 s is never shown alone
    assert [seen.index(s) for s in shown] == [0] * 4 + [2] * 6 + [3]
    every = TimedRecorder(lambda s: None, fps=10, every=4)
    for s in seen:
        every.see(s)
    assert [seen.index(s) for s in every.states()] == [0, 2, 2]  # frames 0, 4, 8


def test_timed_recorder_draws_each_state_once_and_refuses_time_going_back():
    env = _env()
    state = env.world.render_state()
    drawn = []
    renderer = Renderer(env.config, size=160)

    def draw(s):
        drawn.append(s.time)
        return renderer.render(s)

    record = TimedRecorder(draw, fps=4)
    for t in (0.0, 2.0, 2.1):
        record.see(_at_time(state, t))
    frames = list(record.frames())
    assert len(frames) == 9 and drawn == [0.0, 2.0]  # 2.1 s comes after the last frame
    assert all(f is frames[0] for f in frames[:8])  # a held state is one picture
    with pytest.raises(ValueError, match="clear"):
        record.see(_at_time(state, 1.0))
    record.clear()
    record.see(_at_time(state, 1.0))
    (only,) = record.states()  # frames start at the first state's time
    assert only.time == 1.0 and record.seen == 1
    for bad in ({"fps": 0}, {"fps": 2.5}, {"every": 0}, {"max_frames": 0}):
        with pytest.raises(ValueError):
            TimedRecorder(draw, **bad)


def test_timed_recorder_writes_a_video_of_its_frames(tmp_path):
    image = pytest.importorskip("PIL.Image")
    env = _env()
    state = env.world.render_state()
    record = TimedRecorder(Renderer(env.config, size=160).render, fps=5, max_frames=4)
    for t in (0.0, 0.5, 3.0):
        record.see(_at_time(state, t))
    path = record.save(tmp_path / "ep.gif")
    with image.open(path) as im:  # Pillow merges equal neighbours: count the time instead
        assert im.size[0] == Renderer(env.config, size=160).viewport.width
        total = 0
        for k in range(im.n_frames):
            im.seek(k)
            total += im.info["duration"]
    assert total == 4 * 200  # max_frames of 1/5 s each


# ----------------------------------------------------------------- palette
def _linear(c):
    c = np.asarray(c, dtype=float) / 255
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# Machado, Oliveira, Fernandes (2009), severity 1.0, on linear RGB
CVD = {"protanopia": [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216],
                      [-0.003882, -0.048116, 1.051998]],
       "deuteranopia": [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413],
                        [-0.011820, 0.042940, 0.968881]],
       "tritanopia": [[1.255528, -0.076749, -0.178779], [-0.078411, 0.930809, 0.147602],
                      [0.004733, 0.691367, 0.303900]]}


def _lab(linear):
    xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722],
                    [0.0193, 0.1192, 0.9505]]) @ np.clip(linear, 0, 1)
    xyz /= np.array([0.9505, 1.0, 1.089])
    f = np.where(xyz > 0.008856, np.cbrt(xyz), 7.787 * xyz + 16 / 116)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def _delta_e(a, b, matrix=None):
    la, lb = _linear(a), _linear(b)
    if matrix is not None:
        la, lb = np.asarray(matrix) @ la, np.asarray(matrix) @ lb
    return float(np.linalg.norm(_lab(la) - _lab(lb)))


def test_every_hue_of_the_video_comes_from_the_okabe_ito_palette():
    used = [*STATUS_COLOURS.values(), TASK_WAITING, TASK_HELD, TASK_DONE, BEAM_HIT,
            *LAYER_COLOURS.values()]
    assert all(palette.is_palette_colour(c) for c in used), used
    assert TASK_WAITING == palette.VERMILLION and palette.ORANGE not in used


def test_waiting_tasks_inspecting_robots_and_bump_headings_differ_for_every_viewer():
    # the three near-identical oranges of before: (213, 94, 0), (230, 159, 0), (255, 140, 0)
    trio = [TASK_WAITING, STATUS_COLOURS[Status.INSPECTING], LAYER_COLOURS["bump"]]
    for i in range(3):
        for j in range(i + 1, 3):
            assert _delta_e(trio[i], trio[j]) > 30
            for name, matrix in CVD.items():
                assert _delta_e(trio[i], trio[j], matrix) > 15, (name, trio[i], trio[j])
    before = [(213, 94, 0), (230, 159, 0), (255, 140, 0)]
    assert _delta_e(before[1], before[2], CVD["deuteranopia"]) < 15  # the test can fail
    # within each kind (robot bodies, task discs, heading marks) every colour is distinct
    kinds = [list(STATUS_COLOURS.values()), [TASK_WAITING, TASK_HELD, TASK_DONE],
             [LAYER_COLOURS[k] for k in ("goal", "avoid", "predict", "bump")]]
    for colours in kinds:
        for i, a in enumerate(colours):
            for b in colours[i + 1:]:
                assert min(_delta_e(a, b, m) for m in [None, *CVD.values()]) > 10, (a, b)
