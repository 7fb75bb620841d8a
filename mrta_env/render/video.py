"""Save rendered episodes as GIF (Pillow) or MP4 (imageio with imageio-ffmpeg).

Two recorders: :class:`TimedRecorder` keeps render states seen at any simulated times and
writes frames at uniform simulated times (one video second per simulated second at its
``fps``), the recorder of ``mrta run --video``; :class:`EpisodeRecorder` keeps one frame per
call, whatever the simulated time between calls (one per decision step, say):

>>> env = mrta_env.parallel_env(render_mode="rgb_array", num_robots=5,
...                             task_file="tasks.csv")  # doctest: +SKIP
>>> record = EpisodeRecorder(env, every=2)  # doctest: +SKIP
>>> obs, infos = env.reset(seed=0); record.capture()  # doctest: +SKIP
>>> while env.agents:  # doctest: +SKIP
...     obs, *_ = env.step(actions); record.capture()
>>> record.save("episode.gif")  # doctest: +SKIP

The format follows the file suffix. Both writers need the optional ``video`` extra
(:data:`INSTALL_HINT`). Files are written under a temporary name in the target
folder and renamed into place, so a reader never sees a half-written video.
"""

from __future__ import annotations

import math
import os
import secrets
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:  # the views are records; importing them at run time is not needed
    from ..sim.views import RenderState

GIF_SUFFIXES = (".gif",)
MP4_SUFFIXES = (".mp4",)
SUFFIXES = GIF_SUFFIXES + MP4_SUFFIXES
INSTALL_HINT = ("pip install pillow imageio imageio-ffmpeg (mrta's extra [video]: pip install "
                "'mrta[video]' beside an installed mrta, pip install -e '.[video]' in a clone)")


class RenderingEnv(Protocol):
    """Anything with an ``rgb_array`` ``render()``, like :class:`mrta_env.MRTAParallelEnv`."""

    render_mode: str | None
    metadata: dict[str, Any]

    def render(self) -> np.ndarray | None: ...


def _checked(frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
    """The frames as equal-shape ``(H, W, 3)`` uint8 arrays, checked one by one as they are
    written (ValueError at the first bad one, or for none)."""
    shape = None
    for k, f in enumerate(frames):
        f = np.asarray(f)
        if f.dtype != np.uint8 or f.ndim != 3 or f.shape[2] != 3:
            raise ValueError(f"frame {k} must be an (H, W, 3) uint8 array, got shape "
                             f"{f.shape} and dtype {f.dtype}")
        if shape is None:
            shape = f.shape
        elif f.shape != shape:
            raise ValueError(f"frame {k} has shape {f.shape}, frame 0 has {shape}; all frames "
                             "must have the same size")
        yield f
    if shape is None:
        raise ValueError("no frames to save")


def _write_gif(frames: Iterator[np.ndarray], path: Path, fps: int) -> None:
    try:
        from PIL import Image
    except ImportError as exc:
        raise ImportError(f"saving a GIF needs Pillow: {INSTALL_HINT}") from exc
    first = Image.fromarray(next(frames))
    # GIF stores delays in hundredths of a second; Pillow merges identical neighbours. The
    # later frames are made one at a time (Pillow keeps each as a palette image).
    first.save(path, format="GIF", save_all=True,
               append_images=(Image.fromarray(f) for f in frames),
               duration=max(20, round(1000 / fps)), loop=0, optimize=False)


def _write_mp4(frames: Iterator[np.ndarray], path: Path, fps: int) -> None:
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401 - imageio's FFMPEG plugin needs it
    except ImportError as exc:
        raise ImportError(f"saving an MP4 needs imageio and imageio-ffmpeg: {INSTALL_HINT}"
                          ) from exc
    first = next(frames)
    h, w = first.shape[:2]
    pad = ((0, h % 2), (0, w % 2), (0, 0))  # H.264 in yuv420p needs even sizes
    odd = any(p[1] for p in pad)
    with imageio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                            pixelformat="yuv420p", macro_block_size=2,
                            ffmpeg_log_level="error") as writer:
        for frame in _chain(first, frames):
            writer.append_data(np.pad(frame, pad, mode="edge") if odd else frame)


def save_video(frames: Iterable[np.ndarray], path: str | os.PathLike, fps: int = 10) -> Path:
    """Write ``frames`` (equal-size ``(H, W, 3)`` uint8 arrays, any iterable: they are
    written as they come, so a generator keeps one frame in memory) to ``path`` at ``fps``
    frames per second; ``.gif`` (Pillow) or ``.mp4`` (H.264 via imageio-ffmpeg). Creates the
    parent folder; returns the path written. Raises ValueError for an unknown suffix or bad
    frames, ImportError naming the missing package; nothing is left at ``path`` then."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"unknown video suffix {path.suffix!r} in {str(path)!r}; use one of "
                         f"{', '.join(SUFFIXES)}")
    if not (isinstance(fps, (int, np.integer)) and fps > 0):
        raise ValueError(f"fps must be a positive integer, got {fps!r}")
    checked = _checked(frames)
    first = next(checked, None)
    if first is None:
        raise ValueError("no frames to save")
    write = _write_gif if suffix in GIF_SUFFIXES else _write_mp4
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.tmp{suffix}")
    try:
        write(_chain(first, checked), tmp, int(fps))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _chain(first: np.ndarray, rest: Iterator[np.ndarray]) -> Iterator[np.ndarray]:
    yield first
    yield from rest


class EpisodeRecorder:
    """Collects ``env.render()`` frames while an episode runs, then saves them.

    Call :meth:`capture` after ``reset`` and after each ``step``; with ``every=k`` only every
    k-th call renders (the first always does), so long episodes stay small. ``max_frames``
    caps the number kept (later captures are dropped). The env must use
    ``render_mode="rgb_array"``.
    """

    def __init__(self, env: RenderingEnv, every: int = 1, max_frames: int | None = None
                 ) -> None:
        if getattr(env, "render_mode", None) != "rgb_array":
            raise ValueError("EpisodeRecorder needs an env made with render_mode='rgb_array', "
                             f"got render_mode={getattr(env, 'render_mode', None)!r}")
        if not (isinstance(every, int) and every >= 1):
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        if max_frames is not None and max_frames < 1:
            raise ValueError(f"max_frames must be >= 1 or None, got {max_frames!r}")
        self.env, self.every, self.max_frames = env, every, max_frames
        self.frames: list[np.ndarray] = []
        self.calls = 0

    def capture(self) -> bool:
        """Render and keep a frame if this call is due; True when a frame was kept."""
        due = self.calls % self.every == 0
        self.calls += 1
        if not due or (self.max_frames is not None and len(self.frames) >= self.max_frames):
            return False
        frame = self.env.render()
        if frame is None:
            raise RuntimeError("env.render() returned None; is render_mode 'rgb_array'?")
        self.frames.append(frame)
        return True

    def clear(self) -> None:
        """Forget the frames collected so far (for the next episode)."""
        self.frames.clear()
        self.calls = 0

    def save(self, path: str | os.PathLike, fps: int | None = None) -> Path:
        """Write the frames to ``path`` (see :func:`save_video`); ``fps`` defaults to the
        env's ``metadata["render_fps"]`` (10), so ``every=k`` plays k times faster."""
        if fps is None:
            fps = int(getattr(self.env, "metadata", {}).get("render_fps", 10))
        return save_video(self.frames, path, fps)


class TimedRecorder:
    """Frames at uniform simulated times from render states seen at irregular times.

    Frame k shows the simulated time ``k / fps`` s (k from the first state's time, 0 after
    ``reset``, up to the last state's): the latest state seen at or before that time
    (sample and hold). Saved at ``fps``
    frames per second, the video runs at one video second per simulated second; with
    ``every=k`` only every k-th of those frames is kept, so the video plays k times faster.

    Feed it with :meth:`see` in time order, as often as the states are available: after
    ``reset`` and each ``step`` (decision instants), and between them wherever the caller can
    observe the world without changing it (``mrta run --video`` observes every control tick
    of the physics model). Between two states seen, the picture holds the earlier one.

    It keeps the states (a few kB each), not pictures: :meth:`frames` draws each state once
    with ``draw`` (for example ``Renderer(cfg).render``) while the video is written, so a
    long episode never holds its pictures in memory. ``max_frames`` caps the frames kept.
    """

    EPS = 1e-6  # s: a state this close after a frame's time still counts for that frame

    def __init__(self, draw: Callable[[RenderState], np.ndarray | None], fps: int = 10,
                 every: int = 1, max_frames: int | None = None) -> None:
        if not (isinstance(fps, (int, np.integer)) and fps > 0):
            raise ValueError(f"fps must be a positive integer (frames per simulated "
                             f"second), got {fps!r}")
        if not (isinstance(every, (int, np.integer)) and every >= 1):
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        if max_frames is not None and max_frames < 1:
            raise ValueError(f"max_frames must be >= 1 or None, got {max_frames!r}")
        self.draw, self.fps, self.every, self.max_frames = draw, int(fps), int(every), max_frames
        self.clear()

    def clear(self) -> None:
        """Forget every state seen (for the next episode)."""
        self._shown: list[RenderState] = []  # one per frame already due (repeats shared)
        self._held: RenderState | None = None
        self._k = 0  # the next frame's index among the uniform times
        self.seen = 0

    def _due(self, time: float) -> bool:
        """Whether frame ``_k``'s time lies before ``time`` (s)."""
        return self._k / self.fps < time - self.EPS

    def _keep(self, state: RenderState) -> None:
        if self._k % self.every == 0 and (self.max_frames is None
                                          or len(self._shown) < self.max_frames):
            self._shown.append(state)
        self._k += 1

    def see(self, state: RenderState) -> None:
        """A state of the world at its own time ``state.time`` (s), not before the last one
        seen (ValueError otherwise: call :meth:`clear` between episodes)."""
        if self._held is None:  # the first frame: the first uniform time from this one on
            self._k = math.ceil(state.time * self.fps - self.EPS * self.fps)
        else:
            if state.time < self._held.time - self.EPS:
                raise ValueError(f"state at {state.time:.3f} s after one at "
                                 f"{self._held.time:.3f} s; call clear() between episodes")
            while self._due(state.time):
                self._keep(self._held)
        self._held = state
        self.seen += 1

    def states(self) -> list[RenderState]:
        """The state each kept frame shows, up to the last state seen (included)."""
        out, k = list(self._shown), self._k
        if self._held is not None:
            while k / self.fps <= self._held.time + self.EPS:
                if k % self.every == 0 and (self.max_frames is None
                                            or len(out) < self.max_frames):
                    out.append(self._held)
                k += 1
        return out

    def frames(self) -> Iterator[np.ndarray]:
        """The kept frames, drawn one by one (a state held over several frames is drawn
        once)."""
        last: tuple[int, np.ndarray] | None = None
        for state in self.states():
            if last is None or last[0] != id(state):
                frame = self.draw(state)
                if frame is None:
                    raise RuntimeError("draw() returned None; use a renderer in rgb_array "
                                       "mode")
                last = (id(state), frame)
            yield last[1]

    def save(self, path: str | os.PathLike) -> Path:
        """Write the frames to ``path`` at :attr:`fps` (see :func:`save_video`)."""
        return save_video(self.frames(), path, self.fps)
