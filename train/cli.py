"""``mrta train``: train the learned allocator (MaskablePPO, event decision mode).

    mrta train [--steps N] [--robots 5,10,15,20] [--tasks 6,12,18,24] [--worlds-dir DIR]
               [--seed S] [--out DIR] [--resume CHECKPOINT] ...

Writes to ``--out``: ``final.zip``, ``best.zip`` (best validation on held-out generated
worlds), ``checkpoints/``, ``episodes.csv``, ``eval.csv``, SB3's ``logs/progress.csv`` and
TensorBoard events (``tensorboard --logdir OUT``), ``run.json`` (the config, timesteps and
wall time) and ``curve.png``. ``torch.set_num_threads(1)`` unless ``--threads`` says
otherwise: on 2-core machines torch's default threads spin and run 5 to 60 times slower.

``--resume`` unpickles the checkpoint, and unpickling runs any code the file holds: only
resume from checkpoints you trust. The checkpoint must match the SHA-256 recorded beside it
(``ckpt.zip.sha256``, which training writes for every model); ``--trust-model`` skips that
check.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from baselines.cli_types import (
    existing_folder,
    finite_non_negative_float,
    finite_positive_float,
    int_at_most,
    non_negative_int,
    output_folder,
    positive_int,
    seed,
    unit_fraction,
)

__all__ = ["build_parser", "check_args", "main", "parse_counts"]

MAX_COPIES = 64  # env copies per team size
MAX_THREADS = 256  # torch threads
MAX_RANGE = 1000  # counts one range of --robots or --tasks may give
MAX_BUFFER_BYTES = 8 * 2**30  # PPO's rollout buffer (observations, masks, values) at most


def parse_counts(text: str) -> tuple[int, ...]:
    """``"5,10,15,20"`` or ranges ``"6-24"`` (every integer; at most :data:`MAX_RANGE`) or a
    mix, as sorted positive integers, each given once."""
    given: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if not part:
                continue
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi - lo >= MAX_RANGE:
                    raise argparse.ArgumentTypeError(f"a range of at most {MAX_RANGE} counts, "
                                                     f"got {part!r}")
                given.extend(range(lo, hi + 1))
            else:
                given.append(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected counts like 5,10,15 or 6-24, got "
                                         f"{text!r}") from None
    if not given or min(given) < 1:
        raise argparse.ArgumentTypeError(f"expected positive counts, got {text!r}")
    if len(set(given)) != len(given):
        raise argparse.ArgumentTypeError(f"a count given more than once in {text!r}")
    return tuple(sorted(given))


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option's default after its help; the description as written."""


def build_parser() -> argparse.ArgumentParser:
    from .train import TrainConfig

    d = TrainConfig()
    counts = ",".join
    p = argparse.ArgumentParser(prog="mrta train", description=__doc__,
                                formatter_class=_Formatter)
    add = p.add_argument
    add("--steps", type=positive_int, default=d.steps, help="robot decisions to train for, in "
        "total (rounded up to whole PPO rollouts: --n-steps x robots of all env copies)")
    add("--robots", type=parse_counts, default=counts(map(str, d.robots)),
        help="team sizes, one env copy each (e.g. 5,10 or 5-8)")
    add("--tasks", type=parse_counts, default=counts(map(str, d.tasks)),
        help="task counts, one drawn per training episode")
    add("--worlds-dir", type=existing_folder, default=None, help="train on the task files of "
        "this folder instead of fresh generated worlds (never the shipped evaluation worlds)")
    add("--seed", type=seed, default=d.seed, help="seed of the worlds, the policy and PPO")
    add("--out", type=output_folder, default=d.out, help="output folder (models, logs, curve)")
    add("--resume", default=None, metavar="ZIP", help="checkpoint to resume from; loading "
        "unpickles it (it can run code), so it must match its recorded SHA-256")
    add("--trust-model", action="store_true", help="resume from a checkpoint whose recorded "
        "SHA-256 is missing or differs (only for files you trust)")
    add("--copies", type=int_at_most(MAX_COPIES), default=d.copies,
        help=f"env copies per team size (at most {MAX_COPIES})")
    add("--k-tasks", type=positive_int, default=d.features.k_tasks,
        help="task slots of the observation (the policy's claim actions)")
    add("--k-mates", type=non_negative_int, default=d.features.k_mates,
        help="teammate slots of the observation")
    add("--n-steps", type=positive_int, default=d.n_steps,
        help="PPO rollout length, in steps of every robot")
    add("--batch-size", type=positive_int, default=d.batch_size,
        help="PPO minibatch size (samples)")
    add("--n-epochs", type=positive_int, default=d.n_epochs, help="PPO epochs per rollout")
    add("--lr", type=finite_positive_float, default=d.learning_rate, help="learning rate")
    add("--gamma", type=unit_fraction, default=d.gamma,
        help="discount per decision step, in (0, 1]")
    add("--ent-coef", type=finite_non_negative_float, default=d.ent_coef,
        help="entropy bonus coefficient")
    add("--eval-every", type=non_negative_int, default=d.eval_every,
        help="validation period in steps (0: none)")
    add("--eval-worlds", type=positive_int, default=d.eval_worlds,
        help="validation worlds per grid point")
    add("--checkpoint-every", type=non_negative_int, default=d.checkpoint_every,
        help="checkpoint period in steps (0: none)")
    add("--bc-episodes", type=non_negative_int, default=d.bc_episodes,
        help="teacher episodes for a behaviour-cloning warm start (0: none)")
    add("--teacher", default=d.teacher, help="allocator(s) to imitate: a name, or per team "
        "size '5:name,15:name,default'")
    add("--max-minutes", type=finite_positive_float, default=None,
        help="stop training after this much wall time (the run is saved)")
    add("--threads", type=int_at_most(MAX_THREADS), default=d.threads,
        help=f"torch threads (at most {MAX_THREADS})")
    add("--no-progress", action="store_true", help="no progress bars")
    add("--verbose", type=int, choices=(0, 1), default=d.verbose,
        help="0: quiet; 1: SB3's training log and the warm start's losses")
    return p


def config_from_args(args: argparse.Namespace) -> object:
    """The :class:`train.train.TrainConfig` of parsed arguments."""
    from mrta_env.api.features import FeatureConfig

    from .train import TrainConfig

    return TrainConfig(
        steps=args.steps, robots=args.robots, tasks=args.tasks, worlds_dir=args.worlds_dir,
        seed=args.seed, out=args.out, copies=args.copies,
        features=FeatureConfig(k_tasks=args.k_tasks, k_mates=args.k_mates),
        n_steps=args.n_steps, batch_size=args.batch_size, n_epochs=args.n_epochs,
        learning_rate=args.lr, gamma=args.gamma, ent_coef=args.ent_coef,
        eval_every=args.eval_every, eval_worlds=args.eval_worlds,
        checkpoint_every=args.checkpoint_every, resume=args.resume, threads=args.threads,
        progress=not args.no_progress, verbose=args.verbose, bc_episodes=args.bc_episodes,
        teacher=args.teacher, max_minutes=args.max_minutes, trust_model=args.trust_model)


def check_args(args: argparse.Namespace) -> None:
    """What the argument types cannot check alone, before any work: every team size fits the
    default deployment of the training arena and its tables fit in memory, every task count
    fits the arena (:func:`mrta_env.sim.placement.packing_bound`), ``--worlds-dir`` holds task
    files of every count, and ``--teacher`` names a teacher for every team size (with
    ``--bc-episodes``). ValueError naming the flag."""
    from mrta_env import ArenaConfig, ConfigError, RobotConfig, make_config
    from mrta_env.config.limits import check_state_size
    from mrta_env.sim.deployment import default_poses
    from mrta_env.sim.placement import packing_bound

    from .vec_env import make_samplers

    arena, robot = ArenaConfig(), RobotConfig()
    for m in args.robots:
        try:
            default_poses(m, arena, robot)
            check_state_size(make_config(num_robots=m, tasks=[{"x": 0, "y": 0,
                                                               "inspections": 1}]),
                             max(args.tasks))
        except ConfigError as exc:
            raise ValueError(f"--robots {m}: {exc}") from None
    bound = packing_bound((arena.width / 2, arena.height / 2), 1.0, 2.0)
    if max(args.tasks) > bound:
        raise ValueError(f"--tasks {max(args.tasks)}: at most {bound} tasks fit the "
                         f"{arena.width:g} x {arena.height:g} m arena 2 m apart and 1 m from "
                         "the walls")
    from mrta_env.api.features import FeatureConfig

    try:
        features = FeatureConfig(k_tasks=args.k_tasks, k_mates=args.k_mates)
    except ConfigError as exc:
        raise ValueError(f"--k-tasks/--k-mates: {exc}") from None
    # float32 observations and masks, and a few numbers per sample (reward, value, ...)
    sample = 4 * (features.size + features.n_actions + 8)
    buffer = args.n_steps * sum(args.robots) * args.copies * sample
    if buffer > MAX_BUFFER_BYTES:
        raise ValueError(f"--n-steps {args.n_steps} x {sum(args.robots) * args.copies} robots "
                         f"x {sample} bytes per sample: the rollout buffer would need about "
                         f"{buffer / 2**30:,.1f} GiB (at most {MAX_BUFFER_BYTES / 2**30:g}); "
                         "lower --n-steps, --k-tasks, --k-mates or the team sizes")
    try:
        make_samplers(args.robots, args.tasks, args.worlds_dir, args.copies)
    except (OSError, ValueError) as exc:
        raise ValueError(f"--worlds-dir {args.worlds_dir}: {exc}") from None
    if args.bc_episodes and not args.resume:
        from .imitation import make_teacher

        for m in args.robots:
            try:
                make_teacher(args.teacher, m, None)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"--teacher {args.teacher!r}: {exc}") from None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``mrta train``; returns the exit status."""
    try:
        import sb3_contrib  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        from policies import TRAIN_INSTALL_HINT

        print(f"mrta train: {TRAIN_INSTALL_HINT} ({exc})", file=sys.stderr)
        return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.resume is not None and not (args.resume and Path(args.resume).is_file()):
        print(f"mrta train: --resume: no checkpoint at {args.resume}", file=sys.stderr)
        return 2
    try:
        check_args(args)
    except ValueError as exc:
        parser.error(str(exc))
    if args.resume:
        from policies.learned.trust import UntrustedModelError, verify_model

        try:
            verify_model(args.resume, trust=args.trust_model)
        except UntrustedModelError as exc:
            print(f"mrta train: --resume {exc}", file=sys.stderr)
            return 2
    from .plot import plot_curve
    from .train import train

    cfg = config_from_args(args)
    command = "mrta train " + " ".join(sys.argv[1:] if argv is None else argv)
    info = train(cfg)  # type: ignore[arg-type]
    info["command"] = command
    Path(args.out, "run.json").write_text(json.dumps(info, indent=2))
    try:
        curve: object = plot_curve(args.out)
    except ImportError as exc:  # matplotlib is in the [eval] extra
        curve = (f"not drawn ({exc}; pip install matplotlib (mrta's extra [eval]), then "
                 "python -m train.plot)")
    print(f"trained {info['timesteps']} steps in {info['wall_s']:.0f} s; final model "
          f"{info['final']}, curve {curve}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
