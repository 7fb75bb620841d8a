"""One episode of a named allocator, optionally shown in a window or recorded as a video
(``mrta run``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pygame loads only when a video is recorded
    from mrta_env.render.video import TimedRecorder


class RecordingEnv:
    """An env that shows the world's state to a :class:`~mrta_env.render.video.TimedRecorder`
    after every ``reset`` and ``step`` and whenever the simulated time moves inside a step
    (the world's watchers, :meth:`mrta_env.sim.core.World.watch`: after every control tick
    of the physics model, after every event of the kinematic one); for
    :func:`policies.rollout`, which needs no change to record.

    The world is watched, not driven: it runs the very steps it runs without a recorder, and
    reading its render state changes nothing, so the episode is the same with and without a
    video. Between two events of the kinematic model a frame holds the state of the last one.
    """

    def __init__(self, env: Any, recorder: TimedRecorder) -> None:
        self._env, self._recorder = env, recorder
        self._env.world.watch(self._watcher)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)

    def _watcher(self, world: Any) -> None:
        self._recorder.see(world.render_state())

    def stop_observing(self) -> None:
        """Stop watching the world."""
        self._env.world.unwatch(self._watcher)

    def reset(self, *args: Any, **kwargs: Any) -> Any:
        self._recorder.clear()
        out = self._env.reset(*args, **kwargs)
        self._watcher(self._env.world)
        return out

    def step(self, actions: Any) -> Any:
        out = self._env.step(actions)
        self._watcher(self._env.world)
        return out


@dataclass
class Episode:
    """An episode's metrics (``env.metrics()``), the video written, if any, and its frame
    count."""

    metrics: dict[str, Any]
    video: Path | None
    frames: int = 0


def run_episode(policy: str, robots: int, task_file: str | os.PathLike[str], seed: int = 0,
                render: bool = False, video: str | os.PathLike[str] | None = None,
                every: int = 1, frame_period: float | None = None,
                options: dict[str, Any] | None = None, fps: int = 10,
                **env_config: Any) -> Episode:
    """Run ``policy`` (a name or variant, see :func:`policies.make_allocator`) with
    ``robots`` robots on ``task_file`` from ``reset(seed)``, in an env built with what the
    allocator's rules need (:func:`policies.make_env`).

    ``render`` shows a pygame window (``render_mode="human"``) at every decision step;
    ``video`` records the episode to a GIF or MP4 at uniform simulated time: ``fps`` frames
    per simulated second, written at ``fps`` frames per second, so one second of video is
    one simulated second; ``every=k`` keeps every k-th of those frames (the video plays k
    times faster). Each frame shows the latest state seen at or before its time: in the
    physics model the state after every control tick (0.1 s by default), in the kinematic
    model the state after its last event (see :class:`RecordingEnv`). Recording changes
    nothing in the episode. Decision steps are events (the same episode as in the grid),
    seconds apart; a ``frame_period`` (s) switches to fixed decision steps of that length,
    which changes the timing of the claims and so the episode. ``options`` go to the
    allocator's constructor (``{"path": "model.zip"}`` for ``learned``; loading a model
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
    target: Any = env
    if video:
        from mrta_env.render.renderer import Renderer
        from mrta_env.render.video import TimedRecorder

        recorder = TimedRecorder(Renderer(env.config).render, fps=fps, every=every)
        target = RecordingEnv(env, recorder)
    try:
        metrics = policies.rollout(target, allocator, seed=seed)
        if video:
            target.stop_observing()
            frames = len(recorder.states())
            return Episode(metrics, Path(recorder.save(video)), frames)
    finally:
        env.close()
    return Episode(metrics, None)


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
