"""``mrta train``: the learned allocator's recipe (:mod:`train.recipe`): behaviour cloning
from the look-ahead planner, DAgger, then PPO fine-tuning, in the kinematic model.

    mrta train [--robots 5,10,15,20] [--tasks 6,12,18,24] [--seed S] [--out DIR]
               [--teacher NAME] [--bc-episodes N] [--dagger-rounds R] [--dagger-episodes N]
               [--steps N] [--max-minutes M] [--resume final.zip] ...

Writes to ``--out``: ``best.safetensors`` (the best validated stage: load it with
``mrta evaluate --model OUT/best.safetensors``), ``final.safetensors`` (the last weights),
``final.zip`` (the SB3 model, for ``--resume``), each stage's weights (``bc``,
``dagger1``, ...), ``eval.csv`` (one validation row per stage), ``episodes.csv`` (PPO
training episodes), ``run.json`` (the command, config, git commit, wall time by stage,
decisions per second), ``curve.png``. ``torch.set_num_threads(1)`` unless ``--threads``:
on 2-core machines torch's default threads spin and run 5 to 60 times slower.

The teacher's work budget is in its name: lookahead's annealing steps per decision
(``plan_iterations`` after a new plan, ``iterations`` otherwise; DAgger's states force new
plans). ``--resume`` unpickles an SB3 zip, which can run any code in it: it must match the
SHA-256 recorded beside it unless ``--trust-model``. The weights files are safetensors, read
without unpickling.

The first-generation trainer (82 features, MaskablePPO over an MLP: ``learned[version=1]``)
is :func:`train.train.train` (Python API).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from baselines.cli_types import (
    finite_non_negative_float,
    finite_positive_float,
    int_at_most,
    non_negative_int,
    output_folder,
    positive_int,
    seed,
    unit_fraction,
)

__all__ = ["build_parser", "check_args", "main", "parse_biases", "parse_counts"]

MAX_COPIES = 64  # env copies per team size
MAX_WORKERS = 64  # collection processes
MAX_THREADS = 256  # torch threads
MAX_WIDTH = 1024  # the network's width d (parameters grow as d^2)
MAX_MIX = 4  # task-mixing blocks (each costs about 1.5 d^2 per task token and decision)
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


def parse_biases(text: str) -> tuple[float, ...]:
    """``"0.5,1,2"`` as finite non-negative floats, each given once (empty: none)."""
    import math

    try:
        out = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers like 0.5,1,2, got {text!r}") \
            from None
    if any(not math.isfinite(b) or b < 0 for b in out):
        raise argparse.ArgumentTypeError(f"expected finite numbers >= 0, got {text!r}")
    if len(set(out)) != len(out):
        raise argparse.ArgumentTypeError(f"a bias given more than once in {text!r}")
    return out


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option's default after its help; the description as written."""


def build_parser() -> argparse.ArgumentParser:
    from .recipe import RecipeConfig

    d = RecipeConfig()
    counts = ",".join
    p = argparse.ArgumentParser(prog="mrta train", description=__doc__,
                                formatter_class=_Formatter)
    add = p.add_argument
    add("--robots", type=parse_counts, default=counts(map(str, d.robots)),
        help="team sizes, one env copy each (e.g. 5,10 or 5-8)")
    add("--tasks", type=parse_counts, default=counts(map(str, d.tasks)),
        help="task counts, one drawn per training episode")
    add("--seed", type=seed, default=d.seed, help="seed of the worlds, the network and PPO")
    add("--out", type=output_folder, default=d.out, help="output folder (weights, logs, curve)")
    add("--teacher", default=d.teacher, help="the allocator to learn from, with its work "
        "budget (lookahead's annealing steps per decision)")
    add("--actions", choices=("claim", "queue"), default=d.actions,
        help="what the network learns to pick: claim (a task to claim now, or waiting) or "
        "queue (also a held task to take after its holder: the teacher's plan heads as labels, "
        "carried out as waiting)")
    add("--bc-episodes", type=non_negative_int, default=d.bc_episodes,
        help="behaviour cloning: teacher episodes (0: none)")
    add("--bc-epochs", type=positive_int, default=d.bc_epochs, help="behaviour cloning epochs")
    add("--dagger-rounds", type=non_negative_int, default=d.dagger_rounds,
        help="DAgger rounds (the network acts, the teacher labels)")
    add("--dagger-episodes", type=non_negative_int, default=d.dagger_episodes,
        help="episodes per DAgger round")
    add("--dagger-epochs", type=positive_int, default=d.dagger_epochs,
        help="epochs of each DAgger refit (on every sample so far)")
    add("--bc-lr", type=finite_positive_float, default=d.lr,
        help="learning rate of the BC and DAgger fits")
    add("--width", type=int_at_most(MAX_WIDTH), default=d.width,
        help=f"the network's width d (at most {MAX_WIDTH}; --resume keeps its model's)")
    add("--mix", type=int_at_most(MAX_MIX, zero=True), default=d.mix,
        help=f"task-mixing blocks: the task tokens attend to each other before scoring "
        f"(0 to {MAX_MIX}; about 1.5 d^2 more multiply-adds per task token each; --resume "
        f"keeps its model's)")
    add("--steps", type=non_negative_int, default=d.steps, help="PPO fine-tuning: robot "
        "decisions in total (rounded up to whole rollouts: --n-steps x robots of all copies; "
        "0: no PPO)")
    add("--n-steps", type=positive_int, default=d.n_steps,
        help="PPO rollout length, in steps of every robot")
    add("--batch-size", type=positive_int, default=d.ppo_batch,
        help="PPO minibatch size (samples)")
    add("--n-epochs", type=positive_int, default=d.ppo_epochs, help="PPO epochs per rollout")
    add("--lr", type=finite_positive_float, default=d.ppo_lr, help="PPO learning rate")
    add("--ent-coef", type=finite_non_negative_float, default=d.ent_coef,
        help="PPO entropy bonus coefficient")
    add("--clip-range", type=finite_positive_float, default=d.clip_range,
        help="PPO clip range")
    add("--gamma", type=unit_fraction, default=d.gamma,
        help="discount per decision step, in (0, 1]")
    add("--eval-every", type=non_negative_int, default=d.eval_every,
        help="PPO validation period in steps (0: only at the end; every stage is validated "
        "at its end whatever the budget)")
    add("--eval-worlds", type=positive_int, default=d.eval_worlds,
        help="validation worlds per grid point")
    add("--wait-biases", type=parse_biases, default=",".join(f"{b:g}" for b in d.wait_biases),
        help="decoding constants subtracted from the wait logit, tried on the best weights "
        "at the end (empty: none)")
    add("--workers", type=int_at_most(MAX_WORKERS), default=d.workers,
        help=f"processes collecting the teacher's episodes (at most {MAX_WORKERS})")
    add("--copies", type=int_at_most(MAX_COPIES), default=d.copies,
        help=f"PPO env copies per team size (at most {MAX_COPIES})")
    add("--max-minutes", type=finite_positive_float, default=None,
        help="stop after this much wall time (the run is saved and validated)")
    add("--resume", default=None, metavar="ZIP", help="continue the PPO stage of final.zip; "
        "loading unpickles it (it can run code), so it must match its recorded SHA-256")
    add("--init", default=None, metavar="WEIGHTS", help="start BC and DAgger from this "
        "network (a .safetensors weights file, e.g. the shipped model; read without "
        "unpickling, its recorded SHA-256 must match; its width and mixing blocks are kept): "
        "with --bc-episodes 0 the DAgger rounds continue from it")
    add("--trust-model", action="store_true", help="resume from a checkpoint (or --init from "
        "weights) whose recorded SHA-256 is missing or differs (only for files you trust)")
    add("--threads", type=int_at_most(MAX_THREADS), default=d.threads,
        help=f"torch threads (at most {MAX_THREADS})")
    add("--no-progress", action="store_true", help="no progress lines")
    return p


def config_from_args(args: argparse.Namespace) -> object:
    """The :class:`train.recipe.RecipeConfig` of parsed arguments."""
    from .recipe import RecipeConfig

    return RecipeConfig(
        robots=args.robots, tasks=args.tasks, seed=args.seed, out=args.out,
        teacher=args.teacher, actions=args.actions, bc_episodes=args.bc_episodes,
        bc_epochs=args.bc_epochs,
        dagger_rounds=args.dagger_rounds, dagger_episodes=args.dagger_episodes,
        dagger_epochs=args.dagger_epochs, lr=args.bc_lr, width=args.width, mix=args.mix,
        steps=args.steps,
        n_steps=args.n_steps, ppo_batch=args.batch_size, ppo_epochs=args.n_epochs,
        ppo_lr=args.lr, ent_coef=args.ent_coef, clip_range=args.clip_range,
        gamma=args.gamma, eval_every=args.eval_every, eval_worlds=args.eval_worlds,
        workers=args.workers, copies=args.copies, wait_biases=args.wait_biases,
        max_minutes=args.max_minutes,
        resume=args.resume, init=args.init, trust_model=args.trust_model, threads=args.threads,
        progress=not args.no_progress)


def check_args(args: argparse.Namespace) -> None:
    """What the argument types cannot check alone, before any work: every team size fits the
    default deployment of the training arena and its tables fit in memory, every task count
    fits the arena (:func:`mrta_env.sim.placement.packing_bound`), the teacher is an
    allocator that can be built, and the PPO rollout buffer fits in memory. ValueError
    naming the flag."""
    from mrta_env import ArenaConfig, ConfigError, RobotConfig, make_config
    from mrta_env.config.limits import check_state_size
    from mrta_env.sim.deployment import default_poses
    from mrta_env.sim.placement import packing_bound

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
    from policies.learned.sets import MATE_FEATURES, OWN_FEATURES, TASK_FEATURES

    sample = 4 * (len(OWN_FEATURES) + max(args.tasks) * (len(TASK_FEATURES) + 2)
                  + max(args.robots) * (len(MATE_FEATURES) + 1) + 8)
    buffer = args.n_steps * sum(args.robots) * args.copies * sample
    if buffer > MAX_BUFFER_BYTES:
        raise ValueError(f"--n-steps {args.n_steps} x {sum(args.robots) * args.copies} robots "
                         f"x {sample} bytes per sample: the rollout buffer would need about "
                         f"{buffer / 2**30:,.1f} GiB (at most {MAX_BUFFER_BYTES / 2**30:g}); "
                         "lower --n-steps or the team sizes")
    if (args.bc_episodes or args.dagger_rounds) and not args.resume:
        import policies

        try:
            policies.make_allocator(args.teacher)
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
    if args.init is not None and args.resume is not None:
        from .recipe import INIT_WITH_RESUME

        parser.error(INIT_WITH_RESUME)
    if args.init is not None and not (args.init and Path(args.init).is_file()):
        print(f"mrta train: --init: no weights file at {args.init}", file=sys.stderr)
        return 2
    try:
        check_args(args)
    except ValueError as exc:
        parser.error(str(exc))
    if args.init is not None:
        from .recipe import check_init

        try:
            check_init(args.init, args.actions, trust=args.trust_model)
        except ValueError as exc:
            print(f"mrta train: {exc}", file=sys.stderr)
            return 2
    if args.resume:
        from policies.learned.trust import UntrustedModelError, verify_model

        try:
            verify_model(args.resume, trust=args.trust_model)
        except UntrustedModelError as exc:
            print(f"mrta train: --resume {exc}", file=sys.stderr)
            return 2
    from .plot import plot_recipe
    from .recipe import run_recipe

    cfg = config_from_args(args)
    command = "mrta train " + " ".join(sys.argv[1:] if argv is None else argv)
    info = run_recipe(cfg)  # type: ignore[arg-type]
    info["command"] = command
    Path(args.out, "run.json").write_text(json.dumps(info, indent=2))
    try:
        curve: object = plot_recipe(args.out)
    except ImportError as exc:  # matplotlib is in the [eval] extra
        curve = (f"not drawn ({exc}; pip install matplotlib (mrta's extra [eval]), then "
                 "python -m train.plot)")
    best = info["best_stage"]
    ratio = best.get("ratio_teacher")
    how = f", validation {ratio:.3f} x the teacher" if isinstance(ratio, float) else ""
    print(f"trained in {info['wall_s']:.0f} s ({info['ppo_steps']} PPO steps); best model "
          f"{info['best']} (stage {best.get('stage')}{how}); last weights {info['final']}, "
          f"resume from {info['resume_from']}; curve {curve}\n"
          f"evaluate it: mrta evaluate --grid thesis --policies "
          f"learned,lookahead,spatial_queue,greedy,auction,hungarian --model {info['best']} "
          f"--out out/eval-learned")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
