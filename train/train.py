"""Train the learned allocator with MaskablePPO on :class:`train.vec_env.MRTAVecEnv`.

One copy of the env per team size (``robots``, times ``copies``) runs in the event decision
mode; every copy draws a fresh generated world (never the shipped evaluation worlds) with one
of the ``tasks`` counts each episode, or a file from ``worlds_dir``. Logs go to ``out``: SB3's
``logs*/progress.csv`` and TensorBoard events, ``episodes.csv`` (one row per training
episode), ``eval.csv`` (validation on held-out generated worlds), checkpoints in
``checkpoints/``, ``best.zip`` (best validation) and ``final.zip``, each model with its
SHA-256 in ``<model>.zip.sha256`` (:mod:`policies.learned.trust`).

Resuming (``resume``) unpickles the checkpoint, which can run any code in it: the checkpoint
must match its recorded SHA-256 unless ``trust_model`` is set.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from mrta_env.api.features import FeatureConfig
from policies.learned.trust import record_digest, verify_model

from .vec_env import MRTAVecEnv, make_samplers

__all__ = ["TrainConfig", "train"]

REFERENCE = ("greedy", "hungarian_online")  # validation ratios; the best model: vs greedy


@dataclass
class TrainConfig:
    """Everything a training run needs; ``steps`` counts robot decisions (sub-env steps)."""

    steps: int = 1_500_000
    robots: tuple[int, ...] = (5, 10, 15, 20)
    tasks: tuple[int, ...] = (6, 12, 18, 24)
    worlds_dir: str | None = None
    seed: int = 0
    out: str = "runs/learned"
    copies: int = 1
    features: FeatureConfig = field(default_factory=FeatureConfig)
    n_steps: int = 64
    batch_size: int = 800
    n_epochs: int = 5
    learning_rate: float = 1e-4
    gamma: float = 0.995
    gae_lambda: float = 0.95
    ent_coef: float = 0.001
    clip_range: float = 0.2
    net_arch: tuple[int, ...] = (64, 64)
    eval_every: int = 200_000
    eval_worlds: int = 2
    checkpoint_every: int = 200_000
    resume: str | None = None
    threads: int = 1
    progress: bool = True
    verbose: int = 0
    bc_episodes: int = 120
    teacher: str = "hungarian_online"
    max_minutes: float | None = None
    trust_model: bool = False  # resume from a checkpoint without a matching SHA-256

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["features"] = self.features.as_dict()
        return d


def make_vec_env(cfg: TrainConfig) -> Any:
    """The training VecEnv wrapped in ``VecMonitor``, seeded through SB3's ``seed``."""
    from stable_baselines3.common.vec_env import VecMonitor

    venv = MRTAVecEnv(make_samplers(cfg.robots, cfg.tasks, cfg.worlds_dir, cfg.copies),
                      cfg.features)
    return VecMonitor(venv)


def make_model(cfg: TrainConfig, env: Any, logdir: Path) -> Any:
    """A new MaskablePPO, or the checkpoint ``cfg.resume`` bound to ``env``."""
    from sb3_contrib import MaskablePPO
    from stable_baselines3.common.logger import configure

    if cfg.resume:
        verify_model(cfg.resume, trust=cfg.trust_model)  # loading unpickles: check it first
        model = MaskablePPO.load(cfg.resume, env=env, device="cpu")
        model.set_random_seed(cfg.seed + int(model.num_timesteps))
    else:
        arch = list(cfg.net_arch)
        model = MaskablePPO(
            "MlpPolicy", env, n_steps=cfg.n_steps, batch_size=cfg.batch_size,
            n_epochs=cfg.n_epochs, learning_rate=cfg.learning_rate, gamma=cfg.gamma,
            gae_lambda=cfg.gae_lambda, ent_coef=cfg.ent_coef, clip_range=cfg.clip_range,
            policy_kwargs={"net_arch": {"pi": arch, "vf": arch}}, seed=cfg.seed,
            device="cpu", verbose=cfg.verbose)
    formats = ["csv", "tensorboard"] + (["stdout"] if cfg.verbose else [])
    model.set_logger(configure(str(logdir), formats))
    return model


def git_commit(repo: Path | None = None) -> str:
    """The checked-out commit (``-dirty`` when tracked files differ), or ``unknown``."""
    import subprocess

    repo = repo or Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], check=True,
                              capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(repo), "diff", "--quiet", "HEAD", "--",
                                "train", "policies", "mrta_env"], capture_output=True)
        return head + ("-dirty" if dirty.returncode else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _callbacks(cfg: TrainConfig, out: Path, num_envs: int, wall_before: float, t0: float
               ) -> list[Any]:
    """Episode log, validation, checkpoints and the wall-time budget, as ``cfg`` asks."""
    from .callbacks import EVAL_ENV, EpisodeLog, HashedCheckpoints, TimeBudget, Validation
    from .validation import reference_means, validation_worlds

    callbacks: list[Any] = [EpisodeLog(out, wall_offset=wall_before)]
    if cfg.eval_every > 0:
        worlds = validation_worlds(cfg.robots, cfg.tasks, cfg.eval_worlds)
        ref = reference_means(worlds, REFERENCE, EVAL_ENV, cache=out / "reference.json")
        best = json.loads((out / "best.json").read_text()).get("ratio_greedy", float("inf")) \
            if cfg.resume and (out / "best.json").is_file() else float("inf")
        callbacks.append(Validation(out, worlds, ref, cfg.features, cfg.eval_every,
                                    wall_offset=wall_before, best_ratio=best,
                                    verbose=1, start_is_candidate=bool(cfg.bc_episodes)))
    if cfg.checkpoint_every > 0:
        callbacks.append(HashedCheckpoints(max(1, cfg.checkpoint_every // num_envs),
                                           str(out / "checkpoints"), name_prefix="ckpt"))
    if cfg.max_minutes:
        callbacks.append(TimeBudget(cfg.max_minutes * 60.0 - wall_before, t0))
    return callbacks


def train(cfg: TrainConfig) -> dict[str, Any]:
    """Run (or resume) training; returns paths, timesteps and wall time (s). With
    ``cfg.progress``, bars show the warm start and the PPO steps (``cfg.steps`` rounded up to
    whole rollouts, announced first)."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList

    from .progress import PpoProgress, planned_steps

    t0 = time.perf_counter()
    commit = git_commit()
    torch.set_num_threads(cfg.threads)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    prev = json.loads((out / "run.json").read_text()) if cfg.resume and \
        (out / "run.json").is_file() else {}
    wall_before = float(prev.get("wall_s", 0.0))
    env = make_vec_env(cfg)
    logdir = out / ("logs" if not cfg.resume else f"logs_resume_{int(time.time())}")
    model = make_model(cfg, env, logdir)
    if not cfg.resume:
        env.seed(cfg.seed)
    callbacks = _callbacks(cfg, out, env.num_envs, wall_before, t0)
    if cfg.bc_episodes and not cfg.resume:
        from .imitation import pretrain

        pretrain(model, cfg, log=print if cfg.verbose else None, progress=cfg.progress)
    remaining = max(0, cfg.steps - int(model.num_timesteps))
    planned = planned_steps(remaining, cfg.n_steps * env.num_envs)
    if cfg.progress:
        rounded = (f" (--steps rounded up to whole PPO rollouts of {cfg.n_steps} steps x "
                   f"{env.num_envs} robots)" if planned != remaining else "")
        print(f"training {planned} robot decisions{rounded}", file=sys.stderr, flush=True)
        callbacks.append(PpoProgress(planned))
    model.learn(total_timesteps=remaining, callback=CallbackList(callbacks),
                reset_num_timesteps=not cfg.resume)
    final = out / "final.zip"
    model.save(final)
    record_digest(final)
    env.close()
    wall = wall_before + time.perf_counter() - t0
    if not (out / "best.zip").is_file():  # no validation ran, or none was a candidate
        model.save(out / "best.zip")
        record_digest(out / "best.zip")
    info = {"final": str(final), "best": str(out / "best.zip"), "git_commit": commit,
            "timesteps": int(model.num_timesteps), "wall_s": round(wall, 1),
            "config": cfg.as_dict()}
    (out / "run.json").write_text(json.dumps(info, indent=2))
    return info
