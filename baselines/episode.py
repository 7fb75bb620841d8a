"""One episode of a named allocator, optionally shown in a window or recorded as a video
(``mrta run``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any


class _Recorded:
    """An env that captures a frame after every ``reset`` and ``step`` (for
    :func:`policies.rollout`, which needs no change to record)."""

    def __init__(self, env: Any, recorder: Any) -> None:
        self._env, self._recorder = env, recorder

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)

    def reset(self, *args: Any, **kwargs: Any) -> Any:
        out = self._env.reset(*args, **kwargs)
        self._recorder.capture()
        return out

    def step(self, actions: Any) -> Any:
        out = self._env.step(actions)
        self._recorder.capture()
        return out


@dataclass
class Episode:
    """An episode's metrics (``env.metrics()``) and the video written, if any."""

    metrics: dict[str, Any]
    video: Path | None


def run_episode(policy: str, robots: int, task_file: str | os.PathLike[str], seed: int = 0,
                render: bool = False, video: str | os.PathLike[str] | None = None,
                every: int = 1, frame_period: float | None = None,
                options: dict[str, Any] | None = None, **env_config: Any) -> Episode:
    """Run ``policy`` (a name or variant, see :func:`policies.make_allocator`) with
    ``robots`` robots on ``task_file`` from ``reset(seed)``, in an env built with what the
    allocator's rules need (:func:`policies.make_env`).

    ``render`` shows a pygame window (``render_mode="human"``) at every decision step;
    ``video`` records off-screen frames (every ``every``-th decision step) to a GIF or MP4.
    Decision steps are events (the same episode as in the grid), seconds apart; a
    ``frame_period`` (s) switches to fixed decision steps of that length for a smoother
    picture, which changes the timing of the claims and so the episode. ``options`` go to
    the allocator's constructor (``{"path": "model.zip"}`` for ``learned``; loading a model
    unpickles it and can run any code in it, so it must match its recorded SHA-256 unless
    ``"trust": True``, see :mod:`policies.learned.trust`).
    """
    import policies

    if render and video:
        raise ValueError("--render shows a window and --video records off-screen frames; "
                         "give one of them")
    mode = "human" if render else ("rgb_array" if video else None)
    if frame_period is not None:
        env_config = {**env_config, "decision_mode": "fixed", "fixed_period": frame_period}
    allocator = policies.make_allocator(policy, **(options or {}))
    env = policies.make_env(allocator, render_mode=mode, num_robots=robots,
                            task_file=str(task_file), **env_config)
    recorder = None
    target: Any = env
    if video:
        from mrta_env.render.video import EpisodeRecorder

        recorder = EpisodeRecorder(env, every=every)
        target = _Recorded(env, recorder)
    try:
        metrics = policies.rollout(target, allocator, seed=seed)
        path = Path(recorder.save(video)) if recorder is not None else None
    finally:
        env.close()
    return Episode(metrics, path)


SHOWN = ("completion_time", "all_tasks_complete", "truncated", "tasks_completed",
         "inspections", "mean_sim_time", "mean_distance", "mean_idle_time", "total_energy",
         "messages_sent", "bytes_sent", "collisions")
UNITS = {"completion_time": "s", "mean_sim_time": "s", "mean_distance": "m",
         "mean_idle_time": "s", "total_energy": "J"}


def format_metrics(metrics: dict[str, Any]) -> str:
    """The main metrics as aligned text lines with units."""
    lines = []
    for key in SHOWN:
        value = metrics[key]
        text = f"{value:.2f}" if isinstance(value, float) else str(value)
        unit = UNITS.get(key, "")
        lines.append(f"  {key:20s} {text} {unit}".rstrip())
    return "\n".join(lines)
