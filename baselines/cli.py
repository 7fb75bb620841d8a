"""The ``mrta`` command line.

Subcommands: ``run`` (one episode of an allocator), ``evaluate`` (a grid of runs, summary,
figures, report), ``make-worlds`` (a new set of thesis or scenario worlds), ``scenarios``
(the scenario suite: priorities, deadlines, discovery), ``demo`` (one rendered episode
with random valid claims), ``bench env|motion|coordination|allocators`` (speed benchmarks),
``optimal`` (the optimal makespan of a world) and ``train`` (the learned allocator, extra
``[train]``). Run ``mrta <command> --help`` for the options.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from .cli_types import (
    config_value,
    existing_file,
    int_at_most,
    name_flag,
    optional_video_file,
    positive_int,
    seed,
    task_file,
    video_file,
)

Handler = Callable[[argparse.Namespace], int]
# the env config keys the flags of run and demo set
RUN_FLAGS = {"num_robots": "--robots", "fixed_period": "--frame-period",
             "task_file": "--task-file"}


def _run(args: argparse.Namespace) -> int:
    from .episode import format_metrics, run_episode

    if args.render and args.video:
        print("mrta run: --render (a window) and --video (off-screen frames) exclude each "
              "other; give one", file=sys.stderr)
        return 2
    try:
        if args.model is not None and args.policy.split("[")[0] != "learned":
            raise ValueError("--model is the learned allocator's model: give --policy learned")
        options: dict[str, object] = {}
        if args.model is not None:
            from policies.learned.trust import verify_model

            try:  # before the episode: a model is unpickled on load
                verify_model(args.model, trust=args.trust_model)
            except ValueError as exc:
                raise ValueError(f"--model {exc}") from None
            options = {"path": args.model, "trust": args.trust_model}
        _check_world(args.robots, args.task_file, args.frame_period)
        episode = run_episode(args.policy, args.robots, args.task_file, seed=args.seed,
                              render=args.render, video=args.video, every=args.every,
                              frame_period=args.frame_period, options=options, fps=args.fps)
    except (ImportError, FileNotFoundError, ValueError) as exc:
        flags = {**RUN_FLAGS, args.task_file: "--task-file"}
        print(f"mrta run: {name_flag(str(exc), flags)}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(episode.metrics, indent=2))
    else:
        print(f"{args.policy}, {args.robots} robots, {Path(args.task_file).name}, "
              f"seed {args.seed}")
        print(format_metrics(episode.metrics))
    if episode.video is not None:
        speed = "one simulated second" if args.every == 1 else f"{args.every} simulated seconds"
        print(f"video written to {episode.video} ({episode.frames} frames at {args.fps} fps: "
              f"one video second = {speed})", file=sys.stderr if args.json else sys.stdout)
    return 0


def _check_world(robots: int, task_file: str, frame_period: float | None) -> None:
    """The episode's world as the env will check it at construction (task file, team,
    start poses, memory), before anything runs: a ConfigError naming what is wrong."""
    import mrta_env
    from mrta_env.sim.scenario import build_scenario

    fixed = {"decision_mode": "fixed", "fixed_period": frame_period} if frame_period else {}
    build_scenario(mrta_env.make_config(num_robots=robots, task_file=task_file, **fixed))


def _demo(args: argparse.Namespace) -> int:
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    import numpy as np

    import mrta_env
    from mrta_env.render.video import EpisodeRecorder

    world = Path(args.task_file) if args.task_file else mrta_env.worlds.path("t12_w00")
    try:
        env = mrta_env.parallel_env(render_mode="rgb_array" if args.video else None,
                                    num_robots=args.robots, task_file=str(world),
                                    decision_mode="fixed", fixed_period=1.0)
    except ValueError as exc:  # a ConfigError or TaskFileError, before the episode
        print(f"mrta demo: {name_flag(str(exc), {**RUN_FLAGS, str(world): '--task-file'})}",
              file=sys.stderr)
        return 2
    recorder = EpisodeRecorder(env, every=args.every) if args.video else None
    obs, _ = env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    if recorder:
        recorder.capture()
    while env.agents:
        actions = {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in env.agents}
        obs, *_ = env.step(actions)
        if recorder:
            recorder.capture()
    metrics = env.metrics()
    if args.json:
        print(json.dumps(metrics, indent=2))
    else:
        from .episode import format_metrics

        print(f"world {world.name}, {args.robots} robots, random valid claims, seed {args.seed}")
        print(format_metrics(metrics))
    if recorder:
        path = recorder.save(args.video)
        print(f"video written to {path}")
    env.close()
    return 0


def _bench(args: argparse.Namespace) -> int:
    from .bench import run

    try:
        return run(args.what, args.rest)
    except ValueError as exc:  # a value a benchmark checks only as it starts
        print(f"mrta bench {args.what}: {exc}", file=sys.stderr)
        return 2


def _train(args: argparse.Namespace) -> int:
    try:
        from train.cli import main as train_main
    except ImportError as exc:
        from policies import TRAIN_INSTALL_HINT

        print(f"mrta train: {TRAIN_INSTALL_HINT} ({exc})", file=sys.stderr)
        return 2
    return train_main(list(args.rest))


def _policy_name(text: str) -> str:
    """An allocator name or variant for ``--policy``, checked (argparse error otherwise)."""
    from policies import ALLOCATORS

    from .grid import parse_name_list

    try:
        names = parse_name_list(text, ALLOCATORS)
        if len(names) != 1:
            raise ValueError("give one allocator")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"invalid choice {text!r}: {exc}") from None
    return names[0]


def _add_run(sub: argparse._SubParsersAction) -> None:
    from policies import ALLOCATORS

    run = sub.add_parser("run", help="one episode of an allocator; prints its metrics",
                         description="Run one episode of an allocator on a task file and "
                         "print its metrics (completion time, distances, idle time, "
                         "messages, ...).")
    run.add_argument("--policy", required=True, type=_policy_name, metavar="NAME",
                     help=f"allocator: {', '.join(ALLOCATORS)}, or a variant such as "
                     "spatial_queue[matrix=own] or greedy[retire=when_useless]")
    run.add_argument("--robots", type=positive_int, required=True, help="team size")
    run.add_argument("--task-file", type=task_file, required=True, metavar="FILE",
                     help="task CSV (x,y,inspections[,arrival_time,deadline,priority]), or "
                     "the name of a shipped world, from any folder: t06_w00 .. t24_w09 "
                     "(tNN_wKK: NN tasks, world KK)")
    run.add_argument("--seed", type=seed, default=0, help="episode seed (default 0)")
    run.add_argument("--render", action="store_true", help="show the episode in a window")
    run.add_argument("--video", type=video_file,
                     help="record the episode to this GIF or MP4 file at uniform simulated "
                     "time (its folder is checked before the episode; the episode is the "
                     "same as without a video). MP4 is smaller and faster for long episodes: "
                     "a GIF holds every frame in memory while it is written")
    run.add_argument("--fps", type=int_at_most(1000), default=10,
                     help="video: frames per simulated second, played at that rate, so one "
                     "second of video is one simulated second (default 10). Physics: each "
                     "frame shows the state after the last control tick (0.1 s) before its "
                     "time; kinematic: the state of the last decision step")
    run.add_argument("--every", type=positive_int, default=1,
                     help="video: keep every k-th frame, so the video plays k times faster "
                     "than simulated time (default 1)")
    run.add_argument("--frame-period", type=config_value("fixed_period",
                                                         decision_mode="fixed"),
                     metavar="SECONDS",
                     help="render/video: fixed decision steps of this length instead of "
                     "events, for smoother frames (changes the episode; a whole number of "
                     "control periods, 0.1 s)")
    run.add_argument("--model", type=existing_file, metavar="FILE",
                     help="learned allocator: its model (default: the one that ships): "
                     "weights (.safetensors, read without unpickling) or a version-1 zip, "
                     "which is unpickled and can run any code in it, so it must match the "
                     "SHA-256 recorded beside it (ZIP.sha256)")
    run.add_argument("--trust-model", action="store_true",
                     help="load --model even without a matching recorded SHA-256 (only for "
                     "files you trust)")
    run.add_argument("--json", action="store_true", help="print the metrics as JSON")
    run.set_defaults(handler=_run)


def build_parser() -> argparse.ArgumentParser:
    from .runner import package_version

    parser = argparse.ArgumentParser(prog="mrta", description="Multi-robot task allocation "
                                     "after Lenagh (2013): simulate, compare, benchmark.")
    parser.add_argument("--version", action="version", version=f"mrta {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    _add_run(sub)
    from .cli_eval import add_evaluate, add_make_worlds, add_scenarios
    from .cli_optimal import add_optimal

    add_evaluate(sub)
    add_make_worlds(sub)
    add_scenarios(sub)
    add_optimal(sub)

    demo = sub.add_parser("demo", help="one rendered episode with random valid claims",
                          description="Run one episode with random valid claims, print its "
                          "metrics and (by default) save it as a video.")
    demo.add_argument("--robots", type=positive_int, default=5, help="team size (default 5)")
    demo.add_argument("--task-file", type=task_file, metavar="FILE",
                      help="task CSV or a shipped world's name (default: the shipped world "
                      "t12_w00)")
    demo.add_argument("--seed", type=seed, default=0, help="episode seed (default 0)")
    demo.add_argument("--video", type=optional_video_file, default="out/demo.gif",
                      help="GIF or MP4 to write (default out/demo.gif; '' for none)")
    demo.add_argument("--every", type=positive_int, default=2,
                      help="keep every k-th frame, one frame per simulated second (default 2)")
    demo.add_argument("--json", action="store_true", help="print the metrics as JSON")
    demo.set_defaults(handler=_demo)

    from .bench import BENCHMARKS

    bench = sub.add_parser("bench", help="benchmarks: " + ", ".join(BENCHMARKS),
                           description="Benchmarks that print ratios measured side by side "
                           "in one run (every one of mrta's: baselines.bench). Extra options "
                           "go to the benchmark (mrta bench env --help).")
    bench.add_argument("what", choices=list(BENCHMARKS))
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="options of the benchmark")
    bench.set_defaults(handler=_bench)

    train = sub.add_parser("train", add_help=False,
                           help="train the learned allocator (MaskablePPO; extra [train])",
                           description="Train the learned allocator; mrta train --help lists "
                           "its options.")
    train.add_argument("rest", nargs=argparse.REMAINDER, help="options of mrta train")
    train.set_defaults(handler=_train)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["train"]:  # every option, --help included, belongs to mrta train
        return _train(argparse.Namespace(rest=argv[1:]))
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.handler
    return handler(args)


if __name__ == "__main__":
    raise SystemExit(main())
