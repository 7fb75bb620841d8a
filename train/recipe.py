"""The learned allocator's recipe (``mrta train``): behaviour cloning from the look-ahead
planner, DAgger, then PPO fine-tuning, all in the kinematic model; validation after every
stage; the best validated weights kept.

Stages (each writes a row of ``eval.csv`` and its weights ``<stage>.safetensors``), with
``actions`` ``"queue"`` (the default: the network may pick a held task, and learns the
teacher's plan heads, :func:`train.distill.plan_heads`) or ``"claim"`` (claims only, the
teacher's actions as labels); the weights files record it in their metadata:

1. **bc**: ``bc_episodes`` episodes in which the teacher acts and labels
   (:mod:`train.distill`), a fit of ``bc_epochs`` epochs.
2. **dagger1..N**: ``dagger_rounds`` rounds of ``dagger_episodes`` episodes in which the
   current network acts and the teacher labels what it visits; each round refits on every
   sample so far (``dagger_epochs`` epochs, from the previous weights).
3. **ppo**: MaskablePPO (:class:`train.set_policy.SetPolicy`) from the last weights on the
   completion-time reward (:data:`train.vec_env.DEFAULT_REWARDS`) in a
   :class:`train.set_env.SetVecEnv` of the training team sizes, ``steps`` robot decisions,
   validated every ``eval_every`` steps and at the end, whatever the budget.

**Validation**: the learned allocator (deterministic, the current weights) on held-out
generated worlds (:func:`train.validation.validation_worlds`, seed 777, ``eval_worlds`` per
grid point), kinematic, seed 0, through the evaluation runner; the score is the mean over
grid points of its mean completion time divided by the teacher's on the same worlds
(``ratio_teacher``; also ``ratio_hungarian_online``). ``best.safetensors`` is the stage with
the lowest ``ratio_teacher`` among the trained ones (an untrained network is never a
candidate: with ``bc_episodes=0`` and no DAgger the first candidate is the first PPO
validation). ``final.safetensors`` are the last weights, ``final.zip`` the SB3 model for
``--resume`` (which continues the PPO stage). Every weights file has its SHA-256 beside it.

**Starting from a model** (``init``, ``mrta train --init WEIGHTS``): the network starts from
a weights file of this network (the shipped model, or a run's ``best.safetensors``; read
without unpickling, its recorded SHA-256 checked) instead of random weights, with the file's
width and mixing blocks and its wait bias folded in; the BC stage, if any, fits it further,
and with ``bc_episodes=0`` the DAgger rounds continue from it directly (the learner that
acts in the first round is the file's network as it decides). It is validated first (stage
``init``, a candidate for ``best``). A wait-bias schedule for larger teams in the file
(``wait_bias_by_team``) is not carried over: calibrate again with :mod:`train.wait_bias`.

**Calibration of waiting**: robots that each decide alone wait more, in closed loop, than the
planner they imitate (each one's probability of waiting is high where the planner sends one
of several robots). After every BC or DAgger fit the network is validated as it is and with
each of ``wait_biases`` subtracted from its wait logit, and the best bias is folded into the
wait head's output bias (so the next DAgger round's learner acts as the network will be
deployed); when the best model is a PPO stage's, it is tried with the biases at the end (a
bias that validates better is stored in the weights' metadata,
:attr:`policies.learned.net.SetNet.wait_bias`).

Timing (``run.json`` ``timing``): wall seconds per stage, the teacher's share, and robot
decisions per second of the collection and of the whole PPO loop.
"""

from __future__ import annotations

import csv
import json
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .distill import TEACHER, Dataset, collect, fit
from .set_env import Pads, SetVecEnv
from .vec_env import TRAIN_MAX_TIME, make_samplers

__all__ = ["EVAL_FIELDS", "RecipeConfig", "run_recipe"]

EVAL_FIELDS = ("stage", "ppo_steps", "wall_s", "samples", "accuracy", "ratio_teacher",
               "ratio_hungarian_online", "completion_mean", "all_complete", "best")
VALIDATION_ENV = {"max_time": TRAIN_MAX_TIME, "motion": "kinematic"}


@dataclass
class RecipeConfig:
    """Everything the recipe needs (see the module docstring); ``steps`` counts PPO robot
    decisions (sub-env steps), ``max_minutes`` bounds the whole run's wall time (the PPO
    stage stops early, the run is saved and validated)."""

    robots: tuple[int, ...] = (5, 10, 15, 20)
    tasks: tuple[int, ...] = (6, 12, 18, 24)
    seed: int = 0
    out: str = "runs/learned"
    teacher: str = TEACHER
    actions: str = "queue"
    bc_episodes: int = 1000
    bc_epochs: int = 12
    dagger_rounds: int = 2
    dagger_episodes: int = 150
    dagger_epochs: int = 5
    batch: int = 512
    lr: float = 1e-3
    width: int = 128
    mix: int = 0
    steps: int = 40_000
    n_steps: int = 32
    ppo_batch: int = 1024
    ppo_epochs: int = 4
    ppo_lr: float = 3e-5
    ent_coef: float = 0.0
    clip_range: float = 0.1
    gamma: float = 0.995
    eval_every: int = 20_000
    eval_worlds: int = 2
    wait_biases: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0)
    workers: int = 2
    copies: int = 1
    max_minutes: float | None = None
    resume: str | None = None
    init: str | None = None
    trust_model: bool = False
    threads: int = 1
    progress: bool = True
    extra: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


class _Run:
    """The run's folder, clock, validation and best-model bookkeeping."""

    def __init__(self, cfg: RecipeConfig) -> None:
        from .validation import validation_worlds

        self.cfg = cfg
        self.out = Path(cfg.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.t0 = time.perf_counter()
        prev = self._previous()
        self.wall_before = float(prev.get("wall_s", 0.0)) if cfg.resume else 0.0
        self.best: dict[str, Any] = {"ratio_teacher": float("inf")}
        if cfg.resume and isinstance(prev.get("best_stage"), dict):
            self.best = {"ratio_teacher": float("inf"), **prev["best_stage"]}
        self.timing: dict[str, Any] = dict(prev.get("timing", {})) if cfg.resume else {}
        self.worlds = validation_worlds(cfg.robots, cfg.tasks, cfg.eval_worlds)
        self.csv = self.out / "eval.csv"
        if not cfg.resume or not self.csv.is_file():
            with self.csv.open("w", newline="") as f:
                csv.writer(f).writerow(EVAL_FIELDS)
        self.refs: dict[str, dict[tuple[int, int], float]] | None = None
        self.last_validated: tuple[str, int] | None = None

    def _previous(self) -> dict[str, Any]:
        path = self.out / "run.json"
        return json.loads(path.read_text()) if path.is_file() else {}

    def wall(self) -> float:
        return self.wall_before + time.perf_counter() - self.t0

    def say(self, text: str) -> None:
        if self.cfg.progress:
            print(f"[{self.wall():7.0f} s] {text}", file=sys.stderr, flush=True)

    def references(self) -> dict[str, dict[tuple[int, int], float]]:
        from .validation import reference_means

        if self.refs is None:
            t = time.perf_counter()
            self.refs = reference_means(self.worlds, (self.cfg.teacher, "hungarian_online"),
                                        VALIDATION_ENV, cache=self.out / "reference.json")
            self.timing["validation_references_s"] = round(time.perf_counter() - t, 1)
        return self.refs

    def validate(self, model: Any, stage: str, ppo_steps: int, samples: int = 0,
                 accuracy: float | None = None, candidate: bool = True,
                 wait_bias: float = 0.0) -> dict[str, Any]:
        """Validate the current weights (decoded with ``wait_bias``), log the row, keep the
        best (see the module docstring); returns the row."""
        from .set_policy import export_weights
        from .validation import completion_means

        t = time.perf_counter()
        refs = self.references()
        probe = export_weights(model, self.out / "validating.safetensors",
                               {"wait_bias": wait_bias, "actions": self.cfg.actions})
        runs = self.worlds.runs("learned", VALIDATION_ENV, {"path": str(probe)})
        got, complete = completion_means(runs, with_completion=True)
        ratio = {name: float(np.mean([got[p] / refs[name][p] for p in got]))
                 for name in refs}
        row = {"stage": stage, "ppo_steps": ppo_steps, "wall_s": round(self.wall(), 1),
               "samples": samples, "accuracy": "" if accuracy is None else round(accuracy, 4),
               "ratio_teacher": round(ratio[self.cfg.teacher], 4),
               "ratio_hungarian_online": round(ratio["hungarian_online"], 4),
               "completion_mean": round(float(np.mean(list(got.values()))), 2),
               "all_complete": round(complete, 3), "best": 0}
        if candidate and row["ratio_teacher"] < self.best["ratio_teacher"]:
            row["best"] = 1
            export_weights(model, self.out / "best.safetensors", {
                "stage": stage, "ppo_steps": ppo_steps, "wait_bias": wait_bias,
                "actions": self.cfg.actions})
            self.best = {**{k: row[k] for k in ("stage", "ppo_steps", "ratio_teacher",
                                                "ratio_hungarian_online")},
                         "wait_bias": wait_bias}
            (self.out / "best.json").write_text(json.dumps(
                {**self.best, "per_point": {f"{m}x{n}": v for (m, n), v in got.items()}},
                indent=2))
        self.last_validated = (stage, ppo_steps)
        probe.unlink(missing_ok=True)
        probe.with_name(probe.name + ".sha256").unlink(missing_ok=True)
        with self.csv.open("a", newline="") as f:
            csv.DictWriter(f, fieldnames=EVAL_FIELDS).writerow(row)
        self.timing["validation_s"] = round(self.timing.get("validation_s", 0.0)
                                            + time.perf_counter() - t, 1)
        self.say(f"[eval] {stage}: {ratio[self.cfg.teacher]:.3f} x the teacher, "
                 f"{ratio['hungarian_online']:.3f} x hungarian_online"
                 + (" (best so far)" if row["best"] else ""))
        return row

    def out_of_time(self) -> bool:
        m = self.cfg.max_minutes
        return m is not None and self.wall() >= m * 60.0


def _distill(run: _Run, net: Any, samplers: list, pads: Pads, trained: bool = False
             ) -> dict[str, Any]:
    """The BC and DAgger stages; returns their timing. ``trained``: ``net`` starts from
    trained weights (``init``), so DAgger may run without a BC stage."""
    from .set_policy import numpy_params

    cfg = run.cfg
    stages: dict[str, Any] = {}
    data: Dataset | None = None
    plan = [("bc", cfg.bc_episodes, cfg.bc_epochs, False)]
    plan += [(f"dagger{k + 1}", cfg.dagger_episodes, cfg.dagger_epochs, True)
             for k in range(cfg.dagger_rounds)]
    for k, (stage, episodes, epochs, learner_acts) in enumerate(plan):
        if episodes <= 0 or run.out_of_time():
            continue
        if learner_acts and not trained:
            run.say(f"[{stage}] skipped: DAgger needs a trained network (bc_episodes=0 "
                    "and no init)")
            continue
        t = time.perf_counter()
        learner = (net.cfg, numpy_params(net)) if learner_acts else None  # as deployed
        part = collect(samplers, episodes, cfg.seed * 1000 + k + 1, cfg.teacher, pads, cfg.gamma,
                       learner=learner, workers=cfg.workers, queue=cfg.actions == "queue",
                       progress=(lambda i, s=stage, e=episodes: run.say(
                           f"[{s}] {i}/{e} episodes") if i % 20 == 0 or i == e else None))
        t_collect = time.perf_counter() - t
        data = part if data is None else Dataset.join([data, part])
        t = time.perf_counter()
        stats = fit(net, data, epochs=epochs, batch=cfg.batch, lr=cfg.lr, seed=cfg.seed + k)
        t_fit = time.perf_counter() - t
        trained = True
        stages[stage] = {"episodes": episodes, "collect_s": round(t_collect, 1),
                         "teacher_cpu_s": round(part.stats["teacher_seconds"], 3),
                         "episode_cpu_s": round(part.stats["seconds"], 3),
                         "decisions": int(part.stats["decisions"]),
                         "samples": len(part), "fit_s": round(t_fit, 1),
                         "robot_decisions_per_s": round(len(part) / max(t_collect, 1e-9), 1),
                         **{k2: round(v, 4) for k2, v in stats.items()}}
        run.say(f"[{stage}] {len(part)} samples ({len(data)} in all) in {t_collect:.0f} s, "
                f"fit {t_fit:.0f} s, accuracy {stats['accuracy']:.3f}")
        bias = _fold_wait_bias(run, net, stage, len(data), stats["accuracy"])
        stages[stage]["wait_bias"] = bias
        from .set_policy import export_weights

        export_weights(net, run.out / f"{stage}.safetensors",
                       {"stage": stage, "actions": cfg.actions})
    return stages


def _fold_wait_bias(run: _Run, net: Any, stage: str, samples: int, accuracy: float) -> float:
    """Validate the fitted network as it is and with each of ``wait_biases`` subtracted from
    its wait logit; fold the best (0 if none validates better) into the wait head's output
    bias, so that the next DAgger round's learner acts as the network will be deployed.
    Returns the bias folded."""
    import torch

    rows = [(0.0, run.validate(net, stage, 0, samples=samples, accuracy=accuracy))]
    for bias in run.cfg.wait_biases:
        if bias:
            rows.append((float(bias), run.validate(net, f"{stage}, wait bias {bias:g}", 0,
                                                   samples=samples, wait_bias=float(bias))))
    best, _ = min(rows, key=lambda r: (r[1]["ratio_teacher"], r[0]))
    if best:
        with torch.no_grad():
            net.wait[2].bias -= best
        run.say(f"[{stage}] wait bias {best:g} folded into the weights")
    return best


INIT_WITH_RESUME = ("--init and --resume: --resume continues a run's PPO stage with its own "
                    "network; --init starts a new run from a weights file (pick one)")


def run_recipe(cfg: RecipeConfig) -> dict[str, Any]:
    """Run (or resume) the recipe; returns ``run.json``'s content."""
    import torch

    from .set_policy import SetNetTorch, export_weights, net_of
    from .train import git_commit

    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    commit = git_commit()
    if cfg.init and cfg.resume:
        raise ValueError(INIT_WITH_RESUME)
    start = _load_init(cfg) if cfg.init else None  # a bad file: refused before any work
    if start is not None:  # the file's sizes, for the PPO model and run.json too
        cfg = replace(cfg, width=start.cfg.width, mix=start.cfg.mix)
    run = _Run(cfg)
    pads = Pads.of(cfg.robots, cfg.tasks)
    samplers = make_samplers(cfg.robots, cfg.tasks, None)
    from policies.learned import NetConfig

    if cfg.resume:
        model = _load_for_resume(cfg, pads)
        net = net_of(model)
    else:
        net = start if start is not None else SetNetTorch(NetConfig(width=cfg.width,
                                                                    mix=cfg.mix))
        if start is not None:  # the starting point, validated as the runs after it are
            run.validate(net, "init", 0)
        t = time.perf_counter()
        run.timing["stages"] = _distill(run, net, samplers, pads, trained=bool(cfg.init))
        run.timing["distill_s"] = round(time.perf_counter() - t, 1)
        model = _new_ppo(cfg, pads)
        net_of(model).load_state_dict(net.state_dict())
    if cfg.steps > 0 and not run.out_of_time():
        _ppo(run, model)
    elif not np.isfinite(run.best["ratio_teacher"]):
        run.say("[ppo] no PPO steps and no trained stage: validating the network as it is")
    if run.last_validated != ("ppo", int(model.num_timesteps)):  # at the end, whatever the budget
        run.validate(model, "final", int(model.num_timesteps),
                     candidate=bool(run.timing.get("stages")) or model.num_timesteps > 0)
    if cfg.wait_biases and np.isfinite(run.best["ratio_teacher"]) \
            and str(run.best.get("stage", "")).split(",")[0] in ("ppo", "final"):
        _calibrate(run)  # a BC or DAgger stage was calibrated right after its fit
    export_weights(model, run.out / "final.safetensors",
                   {"stage": "final", "ppo_steps": int(model.num_timesteps),
                    "actions": cfg.actions})
    model.save(run.out / "final.zip")
    from policies.learned.trust import record_digest

    record_digest(run.out / "final.zip")
    info = {"final": str(run.out / "final.safetensors"), "best": str(run.out /
                                                                    "best.safetensors"),
            "resume_from": str(run.out / "final.zip"), "git_commit": commit,
            "ppo_steps": int(model.num_timesteps), "wall_s": round(run.wall(), 1),
            "best_stage": run.best, "timing": run.timing, "config": cfg.as_dict(),
            "parameters": int(sum(p.numel() for p in net_of(model).parameters()))}
    if not (run.out / "best.safetensors").is_file():
        export_weights(model, run.out / "best.safetensors",
                       {"stage": "final", "actions": cfg.actions})
        info["best_stage"] = {"stage": "final (untrained: no stage was trained)"}
    (run.out / "run.json").write_text(json.dumps(info, indent=2))
    return info


def _calibrate(run: _Run) -> None:
    """The decoding constant: the best weights validated with each of ``wait_biases``
    subtracted from the wait logit (robots that decide alone wait more in closed loop than
    the planner they imitate); a bias that validates better replaces ``best``."""
    from .set_policy import import_weights

    t = time.perf_counter()
    net = import_weights(run.out / "best.safetensors")
    stage, steps = run.best["stage"], int(run.best.get("ppo_steps", 0))
    for bias in run.cfg.wait_biases:
        if bias:
            run.validate(net, f"{stage}, wait bias {bias:g}", steps, wait_bias=float(bias))
    run.timing["calibrate_s"] = round(time.perf_counter() - t, 1)


def check_init(path: str, actions: str, trust: bool = False) -> Any:
    """The numpy network of an ``init`` weights file (read without unpickling, after its
    recorded SHA-256 is checked, :func:`policies.learned.load_net`), if it is a weights file
    of this network whose actions are ``actions``; else ValueError starting with ``--init``
    and naming the file, in one line."""
    from policies.learned import WeightsError, load_net
    from policies.learned.trust import UntrustedModelError

    try:
        src, _ = load_net(path, trust=trust)  # checks the hash and the shapes
    except (WeightsError, UntrustedModelError, OSError) as exc:
        raise ValueError(f"--init: {' '.join(str(exc).split())}") from None
    if src.actions != actions:
        raise ValueError(f"--init {path}: its network picks {src.actions!r} actions, the run "
                         f"trains {actions!r} (--actions {src.actions})")
    return src


def _load_init(cfg: RecipeConfig) -> Any:
    """The torch network of ``cfg.init`` (:func:`check_init`), with the file's wait bias for
    the largest training team folded into the wait head's output bias, so that the first
    DAgger round's learner acts as the file decides. Its width and task-mixing blocks are the
    file's."""
    import torch

    from .set_policy import import_weights

    assert cfg.init is not None
    src = check_init(cfg.init, cfg.actions, cfg.trust_model)
    net = import_weights(cfg.init)
    with torch.no_grad():
        net.wait[2].bias -= float(src.bias_for(max(cfg.robots)))
    return net


def _new_ppo(cfg: RecipeConfig, pads: Pads) -> Any:
    from sb3_contrib import MaskablePPO
    from stable_baselines3.common.vec_env import VecMonitor

    from .set_policy import SetPolicy

    env = VecMonitor(SetVecEnv(make_samplers(cfg.robots, cfg.tasks, None, cfg.copies), pads,
                               queue=cfg.actions == "queue"))
    env.seed(cfg.seed)
    return MaskablePPO(SetPolicy, env, n_steps=cfg.n_steps, batch_size=cfg.ppo_batch,
                       n_epochs=cfg.ppo_epochs, learning_rate=cfg.ppo_lr, gamma=cfg.gamma,
                       gae_lambda=0.95, ent_coef=cfg.ent_coef, clip_range=cfg.clip_range,
                       policy_kwargs={"width": cfg.width, "mix": cfg.mix}, seed=cfg.seed,
                       device="cpu")


def _load_for_resume(cfg: RecipeConfig, pads: Pads) -> Any:
    from sb3_contrib import MaskablePPO
    from stable_baselines3.common.vec_env import VecMonitor

    from policies.learned.trust import verify_model

    verify_model(cfg.resume, trust=cfg.trust_model)  # loading unpickles: check it first
    env = VecMonitor(SetVecEnv(make_samplers(cfg.robots, cfg.tasks, None, cfg.copies), pads,
                               queue=cfg.actions == "queue"))
    model = MaskablePPO.load(cfg.resume, env=env, device="cpu")
    model.set_random_seed(cfg.seed + int(model.num_timesteps))
    return model


def _ppo(run: _Run, model: Any) -> None:
    """The PPO stage with validation every ``eval_every`` steps and the time budget."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.logger import configure

    from .callbacks import EpisodeLog

    cfg = run.cfg
    model.set_logger(configure(str(run.out / "logs"), ["csv"]))
    collect_s = [0.0]

    class _Stage(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = int(model.num_timesteps) + cfg.eval_every
            self.t_rollout = 0.0

        def _on_rollout_start(self) -> None:
            self.t_rollout = time.perf_counter()

        def _on_rollout_end(self) -> None:
            collect_s[0] += time.perf_counter() - self.t_rollout
            if cfg.eval_every and self.num_timesteps >= self.next_eval:
                self.next_eval += cfg.eval_every
                run.validate(model, "ppo", int(self.num_timesteps))

        def _on_step(self) -> bool:
            if run.out_of_time():
                run.say(f"[ppo] wall-time budget of {cfg.max_minutes} min reached at "
                        f"{self.num_timesteps} steps")
                return False
            return True

    start = int(model.num_timesteps)
    t = time.perf_counter()
    model.learn(total_timesteps=cfg.steps - start if cfg.resume else cfg.steps,
                callback=CallbackList([EpisodeLog(run.out, wall_offset=run.wall()), _Stage()]),
                reset_num_timesteps=not cfg.resume)
    wall = time.perf_counter() - t
    done = int(model.num_timesteps) - start
    run.timing["ppo"] = {"steps": done, "wall_s": round(wall, 1),
                         "collect_s": round(collect_s[0], 1),
                         "robot_decisions_per_s": round(done / max(wall, 1e-9), 1),
                         "collect_robot_decisions_per_s": round(done / max(collect_s[0], 1e-9),
                                                                1)}
    run.say(f"[ppo] {done} steps in {wall:.0f} s ({done / max(wall, 1e-9):.0f} robot "
            f"decisions/s; collection {done / max(collect_s[0], 1e-9):.0f}/s)")
