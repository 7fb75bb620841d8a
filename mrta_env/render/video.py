"""Save rendered episodes as GIF (Pillow) or MP4 (imageio with imageio-ffmpeg).

>>> env = mrta_env.parallel_env(render_mode="rgb_array", num_robots=5,
...                             task_file="tasks.csv")  # doctest: +SKIP
>>> record = EpisodeRecorder(env, every=2)  # doctest: +SKIP
>>> obs, infos = env.reset(seed=0); record.capture()  # doctest: +SKIP
>>> while env.agents:  # doctest: +SKIP
...     obs, *_ = env.step(actions); record.capture()
>>> record.save("episode.gif")  # doctest: +SKIP

The format follows the file suffix. Both writers need the optional ``video`` extra (from the
clone: ``pip install -e '.[video]'``). Files are written under a temporary name in the target
folder and renamed into place, so a reader never sees a half-written video.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

GIF_SUFFIXES = (".gif",)
MP4_SUFFIXES = (".mp4",)
SUFFIXES = GIF_SUFFIXES + MP4_SUFFIXES
INSTALL_HINT = "from the clone: pip install -e '.[video]'"


class RenderingEnv(Protocol):
    """Anything with an ``rgb_array`` ``render()``, like :class:`mrta_env.MRTAParallelEnv`."""

    render_mode: str | None
    metadata: dict[str, Any]

    def render(self) -> np.ndarray | None: ...


def _check_frames(frames: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Frames as a list of equal-shape ``(H, W, 3)`` uint8 arrays; ValueError otherwise."""
    if len(frames) == 0:
        raise ValueError("no frames to save")
    out = [np.asarray(f) for f in frames]
    shape = out[0].shape
    for k, f in enumerate(out):
        if f.dtype != np.uint8 or f.ndim != 3 or f.shape[2] != 3:
            raise ValueError(f"frame {k} must be an (H, W, 3) uint8 array, got shape "
                             f"{f.shape} and dtype {f.dtype}")
        if f.shape != shape:
            raise ValueError(f"frame {k} has shape {f.shape}, frame 0 has {shape}; all frames "
                             "must have the same size")
    return out


def _write_gif(frames: list[np.ndarray], path: Path, fps: int) -> None:
    try:
        from PIL import Image
    except ImportError as exc:
        raise ImportError(f"saving a GIF needs Pillow: {INSTALL_HINT}") from exc
    images = [Image.fromarray(f) for f in frames]
    # GIF stores delays in hundredths of a second; Pillow merges identical neighbours.
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(20, round(1000 / fps)), loop=0, optimize=False)


def _write_mp4(frames: list[np.ndarray], path: Path, fps: int) -> None:
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401 - imageio's FFMPEG plugin needs it
    except ImportError as exc:
        raise ImportError(f"saving an MP4 needs imageio and imageio-ffmpeg: {INSTALL_HINT}"
                          ) from exc
    h, w = frames[0].shape[:2]
    pad = ((0, h % 2), (0, w % 2), (0, 0))  # H.264 in yuv420p needs even sizes
    with imageio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                            pixelformat="yuv420p", macro_block_size=2,
                            ffmpeg_log_level="error") as writer:
        for f in frames:
            writer.append_data(np.pad(f, pad, mode="edge") if any(p[1] for p in pad) else f)


def save_video(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: int = 10) -> Path:
    """Write ``frames`` (equal-size ``(H, W, 3)`` uint8 arrays) to ``path`` at ``fps``
    frames per second; ``.gif`` (Pillow) or ``.mp4`` (H.264 via imageio-ffmpeg). Creates the
    parent folder; returns the path written. Raises ValueError for an unknown suffix or bad
    frames, ImportError naming the missing package."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"unknown video suffix {path.suffix!r} in {str(path)!r}; use one of "
                         f"{', '.join(SUFFIXES)}")
    if not (isinstance(fps, (int, np.integer)) and fps > 0):
        raise ValueError(f"fps must be a positive integer, got {fps!r}")
    checked = _check_frames(frames)
    write = _write_gif if suffix in GIF_SUFFIXES else _write_mp4
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.tmp{suffix}")
    try:
        write(checked, tmp, int(fps))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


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
