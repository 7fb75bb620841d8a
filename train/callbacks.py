"""Training callbacks: episode CSV log, validation on held-out generated worlds, best model."""

from __future__ import annotations

import csv
import json
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

from mrta_env.api.features import FeatureConfig
from policies.learned.trust import record_digest

from .validation import ValidationWorlds, completion_means
from .vec_env import TRAIN_MAX_TIME

__all__ = ["EVAL_ENV", "EpisodeLog", "HashedCheckpoints", "TimeBudget", "Validation"]

EVAL_ENV = {"max_time": TRAIN_MAX_TIME}  # validation episodes stop there too (s)


class _Csv:
    """Append rows to a CSV file, writing the header once."""

    def __init__(self, path: Path, fields: Sequence[str]) -> None:
        self.path, self.fields = path, list(fields)
        if not path.exists():
            with path.open("w", newline="") as f:
                csv.writer(f).writerow(self.fields)

    def write(self, row: dict[str, Any]) -> None:
        with self.path.open("a", newline="") as f:
            csv.DictWriter(f, fieldnames=self.fields).writerow(row)


class EpisodeLog(BaseCallback):
    """One CSV row per finished training episode (``episodes.csv``: timesteps, wall time,
    robots, tasks, completion time, decision steps) and the running mean completion time per
    team size in the SB3 logger (``train/completion_time_m{robots}``)."""

    FIELDS = ("timesteps", "wall_s", "robots", "tasks", "completion_time", "all_tasks_complete",
              "steps")

    def __init__(self, out: Path, window: int = 20, wall_offset: float = 0.0) -> None:
        super().__init__()
        self.csv = _Csv(Path(out) / "episodes.csv", self.FIELDS)
        self.window = window
        self.recent: dict[int, deque[float]] = {}
        self.t0 = time.perf_counter() - wall_offset

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            met = info.get("metrics")
            if met is None:
                continue
            row = {"timesteps": self.num_timesteps,
                   "wall_s": round(time.perf_counter() - self.t0, 1), **met}
            self.csv.write(row)
            q = self.recent.setdefault(met["robots"], deque(maxlen=self.window))
            q.append(met["completion_time"])
        for m, q in self.recent.items():
            self.logger.record_mean(f"train/completion_time_m{m:02d}", float(np.mean(q)))
        return True


class Validation(BaseCallback):
    """Every ``every`` timesteps, the deterministic policy runs the held-out generated
    ``worlds`` (through :func:`train.validation.completion_means`, the evaluation runner);
    ``eval.csv`` gets the mean completion time, its ratio to the reference allocators' per
    grid point means (``reference``: name -> {(robots, tasks): s}), and the best model so far
    (lowest mean ratio to ``target``) is saved as ``best.zip``. The end of training is always
    validated too, whatever the budget (a budget below ``every`` validates the start and the
    end); ``start_is_candidate=False`` (no warm start) keeps the untrained starting point
    from becoming ``best.zip``."""

    def __init__(self, out: Path, worlds: ValidationWorlds, reference: dict[str, dict],
                 features: FeatureConfig, every: int, target: str = "greedy",
                 wall_offset: float = 0.0, best_ratio: float = float("inf"),
                 verbose: int = 0, start_is_candidate: bool = True) -> None:
        super().__init__(verbose)
        self.start_is_candidate = start_is_candidate
        self.last_at = -1
        self.out = Path(out)
        self.worlds = worlds
        self.reference = reference
        self.features = features
        self.every = int(every)
        self.target = target
        self.best = best_ratio
        self.next_at = 0
        self.t0 = time.perf_counter() - wall_offset
        self.csv = _Csv(self.out / "eval.csv", ("timesteps", "wall_s", "mean_completion_time",
                                                *(f"ratio_{r}" for r in reference), "best"))

    def _on_training_start(self) -> None:
        self.next_at = (self.num_timesteps // self.every + 1) * self.every
        if self.num_timesteps == 0:  # the starting point (after any warm start) is a point too
            self.run()

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_at:
            self.next_at += self.every
            self.run()
        return True

    def _on_training_end(self) -> None:
        if self.last_at != self.num_timesteps:
            self.run()

    def run(self) -> dict[str, float]:
        """Evaluate now; returns the logged values."""
        self.last_at = self.num_timesteps
        options = {"model": self.model, "features": self.features, "version": 1}
        got = completion_means(self.worlds.runs("learned", EVAL_ENV, options))
        out: dict[str, float] = {"mean_completion_time": float(np.mean(list(got.values())))}
        for name, ref in self.reference.items():
            out[f"ratio_{name}"] = float(np.mean([got[k] / ref[k] for k in got]))
        ratio = out.get(f"ratio_{self.target}", out["mean_completion_time"])
        untrained = self.num_timesteps == 0 and not self.start_is_candidate
        is_best = ratio < self.best and not untrained
        if is_best:
            self.best = ratio
            self.model.save(self.out / "best.zip")
            record_digest(self.out / "best.zip")
            (self.out / "best.json").write_text(json.dumps(
                {"timesteps": self.num_timesteps, **out, "per_point": {
                    f"{m}x{n}": v for (m, n), v in got.items()}}, indent=2))
        for key, value in out.items():
            self.logger.record(f"eval/{key}", value)
        self.csv.write({"timesteps": self.num_timesteps,
                        "wall_s": round(time.perf_counter() - self.t0, 1), **out,
                        "best": int(is_best)})
        if self.verbose:
            print(f"[eval] {self.num_timesteps} steps: " +
                  ", ".join(f"{k} {v:.3f}" for k, v in out.items()), flush=True)
        return out


class TimeBudget(BaseCallback):
    """Stop training (the model is then saved as usual) once ``seconds`` of wall time have
    passed since ``start`` (a ``time.perf_counter()`` value)."""

    def __init__(self, seconds: float, start: float) -> None:
        super().__init__()
        self.seconds, self.start = float(seconds), float(start)

    def _on_step(self) -> bool:
        if time.perf_counter() - self.start < self.seconds:
            return True
        print(f"[time] wall-time budget of {self.seconds:.0f} s reached at "
              f"{self.num_timesteps} steps", flush=True)
        return False


class HashedCheckpoints(CheckpointCallback):
    """SB3's checkpoints, each with its SHA-256 recorded beside it
    (:func:`policies.learned.trust.record_digest`), so that ``mrta train --resume`` can check
    a checkpoint before unpickling it."""

    def _on_step(self) -> bool:
        saving = self.n_calls % self.save_freq == 0
        going_on = super()._on_step()
        if saving:
            record_digest(self._checkpoint_path(extension="zip"))
        return going_on
