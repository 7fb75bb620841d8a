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

__all__ = ["build_parser", "main", "parse_counts"]


def parse_counts(text: str) -> tuple[int, ...]:
    """``"5,10,15,20"`` or ranges ``"6-24"`` (every integer) or a mix, as sorted unique
    positive integers."""
    out: set[int] = set()
    try:
        for part in text.split(","):
            part = part.strip()
            if not part:
                continue
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                out.update(range(lo, hi + 1))
            else:
                out.add(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected counts like 5,10,15 or 6-24, got "
                                         f"{text!r}") from None
    if not out or min(out) < 1:
        raise argparse.ArgumentTypeError(f"expected positive counts, got {text!r}")
    return tuple(sorted(out))


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option's default after its help; the description as written."""


def build_parser() -> argparse.ArgumentParser:
    from .train import TrainConfig

    d = TrainConfig()
    counts = ",".join
    p = argparse.ArgumentParser(prog="mrta train", description=__doc__,
                                formatter_class=_Formatter)
    add = p.add_argument
    add("--steps", type=int, default=d.steps, help="robot decisions to train for, in total "
        "(rounded up to whole PPO rollouts: --n-steps x robots of all env copies)")
    add("--robots", type=parse_counts, default=counts(map(str, d.robots)),
        help="team sizes, one env copy each (e.g. 5,10 or 5-8)")
    add("--tasks", type=parse_counts, default=counts(map(str, d.tasks)),
        help="task counts, one drawn per training episode")
    add("--worlds-dir", default=None, help="train on the task files of this folder instead "
        "of fresh generated worlds (never the shipped evaluation worlds)")
    add("--seed", type=int, default=d.seed, help="seed of the worlds, the policy and PPO")
    add("--out", default=d.out, help="output folder (models, logs, curve)")
    add("--resume", default=None, metavar="ZIP", help="checkpoint to resume from; loading "
        "unpickles it (it can run code), so it must match its recorded SHA-256")
    add("--trust-model", action="store_true", help="resume from a checkpoint whose recorded "
        "SHA-256 is missing or differs (only for files you trust)")
    add("--copies", type=int, default=d.copies, help="env copies per team size")
    add("--k-tasks", type=int, default=d.features.k_tasks,
        help="task slots of the observation (the policy's claim actions)")
    add("--k-mates", type=int, default=d.features.k_mates,
        help="teammate slots of the observation")
    add("--n-steps", type=int, default=d.n_steps,
        help="PPO rollout length, in steps of every robot")
    add("--batch-size", type=int, default=d.batch_size, help="PPO minibatch size (samples)")
    add("--n-epochs", type=int, default=d.n_epochs, help="PPO epochs per rollout")
    add("--lr", type=float, default=d.learning_rate, help="learning rate")
    add("--gamma", type=float, default=d.gamma, help="discount per decision step")
    add("--ent-coef", type=float, default=d.ent_coef, help="entropy bonus coefficient")
    add("--eval-every", type=int, default=d.eval_every,
        help="validation period in steps (0: none)")
    add("--eval-worlds", type=int, default=d.eval_worlds,
        help="validation worlds per grid point")
    add("--checkpoint-every", type=int, default=d.checkpoint_every,
        help="checkpoint period in steps (0: none)")
    add("--bc-episodes", type=int, default=d.bc_episodes,
        help="teacher episodes for a behaviour-cloning warm start (0: none)")
    add("--teacher", default=d.teacher, help="allocator(s) to imitate: a name, or per team "
        "size '5:name,15:name,default'")
    add("--max-minutes", type=float, default=None,
        help="stop training after this much wall time (the run is saved)")
    add("--threads", type=int, default=d.threads, help="torch threads")
    add("--no-progress", action="store_true", help="no progress bars")
    add("--verbose", type=int, default=d.verbose,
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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``mrta train``; returns the exit status."""
    try:
        import sb3_contrib  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        from policies import TRAIN_INSTALL_HINT

        print(f"mrta train: {TRAIN_INSTALL_HINT} ({exc})", file=sys.stderr)
        return 2
    args = build_parser().parse_args(argv)
    if args.resume and not Path(args.resume).is_file():
        print(f"mrta train: no checkpoint at {args.resume}", file=sys.stderr)
        return 2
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
        curve = (f"not drawn ({exc}; from the clone: pip install -e '.[eval]', then "
                 "python -m train.plot)")
    print(f"trained {info['timesteps']} steps in {info['wall_s']:.0f} s; final model "
          f"{info['final']}, curve {curve}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
