"""The invariant fuzz (issue 35): random small worlds under random radio and faults, every
allocator that has a robot protocol, each episode checked against the world's rules and its
own flags.

    mrta bench fuzz --episodes 3000          # a few thousand distributed episodes (minutes)
    mrta bench fuzz --episodes 500 --ideal   # the same draws in the ideal mode as well
    mrta bench fuzz --episodes 50 --seed 7 --allocators hungarian,greedy

An episode (:class:`Case`) is a random world of 2-8 robots and 1-8 tasks (1-3 inspections
each, some arriving later, in a 10 x 10 m arena), a radio with loss, latency and range, robot
failures (the master's included), a dwell time, an allocator and a seed, in the kinematic
model. :func:`check_episode` asserts what must hold whatever the allocator does:

- no exception but a :class:`~mrta_env.ConfigError` at construction (an impossible world);
- every task's inspections are by distinct robots, at most its requirement, none by a robot
  after it failed or retired, and no two of one task overlap in time (with a dwell of 0: no
  two at one instant);
- the clock never goes back, and the episode ends (complete, stranded or truncated) within
  :data:`STEP_LIMIT` steps;
- the flags (``all_tasks_complete``, ``truncated``, ``end_reason``, ``tasks_completed``,
  ``inspections``) agree with the event log;
- the same seed gives the same episode (every case is run twice and the two digests
  compared).

It prints its counts: episodes, allocators, settings, skipped (construction-time
ConfigErrors) and failures, then each failing case with a line that reproduces it. Exit
status 1 when an episode failed. ``tests/baselines/bench/test_fuzz.py`` runs a bounded
hypothesis fuzz over the same cases in ``make test`` and this command under ``-m slow``.
"""

from __future__ import annotations

import argparse
import hashlib
import signal
import sys
import threading
import time
import warnings
from collections import defaultdict
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from mrta_env import ConfigError

__all__ = ["ARENA", "MAX_TIME", "STEP_LIMIT", "Case", "EpisodeTimeout", "Outcome",
           "check_episode", "distributed_allocators", "draw_case", "main", "run_case",
           "wall_limit"]

ARENA = 10.0  # m, the side of the square arena
MAX_TIME = 200.0  # s, each episode's max_time
STEP_LIMIT = 20_000  # env steps an episode must end within
WALL_LIMIT = 60.0  # s of wall time per episode before it counts as a hang
LOSSES = (0.0, 0.0, 0.05, 0.2, 0.5, 0.9)
LATENCIES = (0.0, 0.0, 0.05, 0.1, 0.3, 1.0)
RANGES = (None, None, 2.0, 4.0, 8.0)  # m; None: unlimited
DWELLS = (0.0, 0.0, 0.5, 2.0)  # s


def distributed_allocators() -> tuple[str, ...]:
    """Every registered allocator whose spec has a robot protocol."""
    import policies

    return tuple(s.name for s in policies.specs() if s.distributed)


@dataclass(frozen=True)
class Case:
    """One fuzzed episode. ``tasks``: ``(x m, y m, inspections, arrival s)`` each;
    ``failures``: ``(time s, robot)`` each; ``range`` m (None: unlimited); ``loss`` the
    probability of losing each copy; ``latency`` and ``dwell`` s."""

    allocator: str
    robots: int
    tasks: tuple[tuple[float, float, int, float], ...]
    loss: float = 0.0
    latency: float = 0.0
    range: float | None = None
    failures: tuple[tuple[float, int], ...] = ()
    dwell: float = 0.0
    seed: int = 0
    coordination: str = "distributed"

    def config(self) -> dict[str, Any]:
        """The env config (keyword arguments of :func:`policies.make_env`)."""
        scheduled = any(t[3] > 0 for t in self.tasks)
        return {
            "num_robots": self.robots, "motion": "kinematic",
            "coordination": self.coordination, "max_time": MAX_TIME,
            "arena": {"width": ARENA, "height": ARENA},
            "tasks": [{"x": x, "y": y, "inspections": k, "arrival_time": a}
                      for x, y, k, a in self.tasks],
            "arrivals": "scheduled" if scheduled else "static",
            "radio": {"loss": self.loss, "latency": self.latency, "range": self.range},
            "faults": {"schedule": [list(f) for f in self.failures]},
            "inspection": {"dwell_time": self.dwell},
        }

    def setting(self) -> tuple[Any, ...]:
        """The case's setting, for counting how many were covered: coordination, loss,
        latency, range, failures (how many, and whether the master's is one), dwell, and
        whether tasks arrive later."""
        return (self.coordination, self.loss, self.latency, self.range, len(self.failures),
                any(r == 0 for _, r in self.failures), self.dwell,
                any(t[3] > 0 for t in self.tasks))

    def __str__(self) -> str:
        return f"Case(**{asdict(self)!r})"


@dataclass
class Outcome:
    """What running a :class:`Case` gave: ``skipped`` (the ConfigError of an impossible
    world, else ''), ``problems`` (each a sentence; empty: every invariant held), the env
    ``steps``, the episode's ``digest``, ``budget_share``, the largest share of a robot's
    window budget its messages took in one window, and ``held_back``, the messages the
    budgets held back (distributed mode)."""

    case: Case
    skipped: str = ""
    problems: list[str] = field(default_factory=list)
    steps: int = 0
    digest: str = ""
    budget_share: float = 0.0
    held_back: int = 0


def draw_case(rng: np.random.Generator, allocators: Sequence[str],
              coordination: str = "distributed") -> Case:
    """A random case (see the module docstring) from ``rng``."""
    robots = int(rng.integers(2, 9))
    half = ARENA / 2 - 1.0
    late = rng.random() < 0.4
    tasks = tuple(
        (round(float(rng.uniform(-half, half)), 2), round(float(rng.uniform(-half, half)), 2),
         int(rng.integers(1, min(3, robots) + 1)),
         round(float(rng.uniform(0.0, 60.0)), 1) if late and rng.random() < 0.5 else 0.0)
        for _ in range(int(rng.integers(1, 9))))
    n_fail = int(rng.choice([0, 0, 1, 1, 2, 3]))
    victims = rng.choice(robots, size=min(n_fail, robots), replace=False).tolist()
    failures = tuple(sorted((round(float(rng.uniform(0.0, 60.0)), 1), int(r))
                            for r in victims))
    return Case(
        allocator=str(rng.choice(list(allocators))), robots=robots, tasks=tasks,
        loss=float(rng.choice(LOSSES)), latency=float(rng.choice(LATENCIES)),
        range=RANGES[int(rng.integers(len(RANGES)))], failures=failures,
        dwell=float(rng.choice(DWELLS)), seed=int(rng.integers(0, 2**16)),
        coordination=coordination)


class _Counting:
    """An env that counts its steps (for :func:`policies.rollout`, which needs no change)."""

    def __init__(self, env: Any) -> None:
        self._env, self.steps = env, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)

    def step(self, actions: Any) -> Any:
        self.steps += 1
        return self._env.step(actions)


class EpisodeTimeout(Exception):  # noqa: N818 - a finding's name, read as a sentence
    """An episode ran past its wall-time limit (a hang)."""


@contextmanager
def wall_limit(seconds: float) -> Iterator[None]:
    """Raise :class:`EpisodeTimeout` in the body after ``seconds`` of wall time (on the main
    thread of a platform with ``SIGALRM``; elsewhere no limit)."""
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable or seconds <= 0:
        yield
        return

    def ring(signum: int, frame: Any) -> None:
        raise EpisodeTimeout(f"the episode ran past {seconds:g} s of wall time (a hang?)")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@dataclass
class _Run:
    """One run of a case: the env (None when refused at construction), its metrics (None
    when it raised), its steps, the error, the team's largest budget share and the messages
    its budgets held back."""

    env: Any
    metrics: dict[str, Any] | None
    steps: int
    error: str
    budget_share: float = 0.0
    held_back: int = 0


def _episode(case: Case, wall_s: float) -> _Run:
    """Build and run ``case`` once (the distributed mode through the allocator's team, whose
    message counts it reads; the env was built with the allocator's rules already)."""
    import policies

    try:
        alloc = policies.make_allocator(case.allocator)
        env = policies.make_env(alloc, **case.config())
    except ConfigError as exc:
        return _Run(None, None, 0, str(exc))
    team = policies.as_distributed(alloc) if case.coordination == "distributed" else None
    counting = _Counting(env)
    try:
        with warnings.catch_warnings(), wall_limit(wall_s):
            warnings.simplefilter("error")
            metrics = policies.rollout(counting, team or alloc, seed=case.seed,
                                       max_steps=STEP_LIMIT)
    except Exception as exc:  # noqa: BLE001 - every exception is a finding
        return _Run(env, None, counting.steps, f"raised {type(exc).__name__}: {exc}")
    share = max((p / b if b else float(p > 0) for p, b in zip(team.peaks, team.budgets)),
                default=0.0) if team else 0.0
    return _Run(env, metrics, counting.steps, "", share,
                sum(team.held_back()) if team else 0)


def digest(env: Any, metrics: dict[str, Any]) -> str:
    """16 hex digits over the episode's event log, inspection log and metrics."""
    h = hashlib.sha256()
    h.update(repr([(e.time, e.kind, e.robot, e.task) for e in env.world.events]).encode())
    h.update(repr(env.inspections).encode())
    h.update(repr(sorted(metrics.items(), key=lambda kv: kv[0])).encode())
    return h.hexdigest()[:16]


def run_case(case: Case, twice: bool = True, wall_s: float = WALL_LIMIT) -> Outcome:
    """Run ``case`` (twice with ``twice``, to compare the digests) and check it; an
    episode past ``wall_s`` s of wall time counts as a hang."""
    run = _episode(case, wall_s)
    if run.env is None:
        return Outcome(case, skipped=run.error)
    if run.metrics is None:
        return Outcome(case, problems=[run.error], steps=run.steps)
    out = Outcome(case, problems=check_episode(run.env, run.metrics, case, run.steps),
                  steps=run.steps, digest=digest(run.env, run.metrics),
                  budget_share=run.budget_share, held_back=run.held_back)
    if twice:
        again = _episode(case, wall_s)
        if again.metrics is None:
            out.problems.append(f"the second run of the same seed {again.error or 'failed'}")
        elif digest(again.env, again.metrics) != out.digest:
            out.problems.append("the same seed gave a different episode")
    return out


def _inspection_problems(env: Any, case: Case) -> list[str]:
    """Inspections by distinct robots, at most the requirement, none by a robot out of play,
    none overlapping another of the same task."""
    problems = []
    out_of_play: dict[int, str] = {}
    per_task: dict[int, list[tuple[float, int]]] = defaultdict(list)
    for e in env.world.events:
        if e.kind in ("failure", "retire"):
            out_of_play[e.robot] = f"{e.kind} at {e.time:.6g} s"
        elif e.kind == "inspection":
            if e.robot in out_of_play:
                problems.append(f"robot {e.robot} inspected task {e.task} at {e.time:.6g} s "
                                f"after its {out_of_play[e.robot]}")
            per_task[e.task].append((e.time, e.robot))
    for task, done in sorted(per_task.items()):
        robots = [r for _, r in done]
        if len(set(robots)) != len(robots):
            problems.append(f"task {task} inspected twice by one robot: {done}")
        if len(done) > case.tasks[task][2]:
            problems.append(f"task {task} inspected {len(done)} times, needs "
                            f"{case.tasks[task][2]}: {done}")
        ends = sorted(t for t, _ in done)
        for a, b in zip(ends, ends[1:]):
            # the later inspection began at b - dwell: not before the earlier one ended,
            # and (dwell 0) never at the same instant
            if b - case.dwell < a - 1e-7 or b <= a + 1e-12:
                problems.append(f"two inspections of task {task} overlap: ended at {a:.9g} "
                                f"and {b:.9g} s with a dwell of {case.dwell:g} s")
    return problems


def _flag_problems(env: Any, metrics: dict[str, Any], case: Case) -> list[str]:
    """The end flags against the event log."""
    problems = []
    events = env.world.events
    completed = {e.task for e in events if e.kind == "completion"}
    all_done = len(completed) == len(case.tasks)
    n_inspections = sum(e.kind == "inspection" for e in events)
    truncated = bool(metrics["truncated"])
    if bool(metrics["all_tasks_complete"]) != all_done:
        problems.append(f"all_tasks_complete is {metrics['all_tasks_complete']} with "
                        f"{len(completed)} of {len(case.tasks)} tasks completed in the log")
    if metrics["tasks_completed"] != len(completed):
        problems.append(f"tasks_completed {metrics['tasks_completed']}, the log has "
                        f"{len(completed)}")
    if metrics["inspections"] != n_inspections or len(env.inspections) != n_inspections:
        problems.append(f"inspections {metrics['inspections']}, the log has {n_inspections}")
    if truncated and (all_done or metrics["time"] < MAX_TIME - 1e-9):
        problems.append(f"truncated at {metrics['time']:.6g} s with {len(completed)} of "
                        f"{len(case.tasks)} tasks complete")
    want = "complete" if all_done else "truncated" if truncated else "stranded"
    if metrics.get("end_reason") != want:
        problems.append(f"end_reason {metrics.get('end_reason')!r}, the log says {want!r}")
    if want == "stranded":
        causes = set(metrics.get("stranded_by", ()))
        kinds = {e.kind for e in events}
        if not causes:
            problems.append("stranded, but stranded_by names no cause")
        if "failures" in causes and "failure" not in kinds:
            problems.append("stranded by failures, but no robot failed")
        if "retirements" in causes and "retire" not in kinds:
            problems.append("stranded by retirements, but no robot retired")
    return problems


def check_episode(env: Any, metrics: dict[str, Any], case: Case, steps: int) -> list[str]:
    """Every invariant of the module docstring that one finished run can break (each broken
    one as a sentence)."""
    problems = []
    if env.agents:
        problems.append(f"the episode did not end within {STEP_LIMIT} steps (t = "
                        f"{env.world.time:.6g} s, agents {env.agents})")
    times = [e.time for e in env.world.events]
    if any(b < a for a, b in zip(times, times[1:])):
        problems.append("the event log's clock goes back")
    if times and times[-1] > MAX_TIME + 1e-9:
        problems.append(f"an event at {times[-1]:.6g} s, after max_time")
    problems += _inspection_problems(env, case)
    if not env.agents:
        problems += _flag_problems(env, metrics, case)
    return problems


def fuzz(episodes: int, seed: int, allocators: Sequence[str], ideal: bool,
         wall_s: float = WALL_LIMIT) -> Iterator[Outcome]:
    """``episodes`` random cases from ``seed`` (each also in the ideal mode with
    ``ideal``), run and checked, in order."""
    rng = np.random.default_rng(seed)
    for _ in range(episodes):
        case = draw_case(rng, allocators)
        yield run_case(case, wall_s=wall_s)
        if ideal:
            yield run_case(Case(**{**asdict(case), "coordination": "ideal"}),
                           wall_s=wall_s)


def _allocator_list(text: str) -> tuple[str, ...]:
    names = tuple(n for n in text.split(",") if n)
    known = distributed_allocators()
    wrong = [n for n in names if n not in known]
    if not names or wrong:
        raise argparse.ArgumentTypeError(
            f"expected allocators with a robot protocol ({', '.join(known)}), got {text!r}")
    return names


def _wall_seconds(text: str) -> float:
    from baselines.cli_types import finite_positive_float

    value = finite_positive_float(text)
    if value > 86_400:
        raise argparse.ArgumentTypeError(f"expected at most 86400 s (a day), got {text!r}")
    return value


def main(argv: list[str] | None = None) -> int:
    from baselines.cli_types import positive_int, seed

    parser = argparse.ArgumentParser(prog="mrta bench fuzz",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=positive_int, default=3000,
                        help="random cases (default 3000)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the draws (default 0)")
    parser.add_argument("--allocators", type=_allocator_list, default=None,
                        help="comma-separated allocators (default: every one with a robot "
                             "protocol)")
    parser.add_argument("--ideal", action="store_true",
                        help="run every case in the ideal mode too")
    parser.add_argument("--wall-limit", type=_wall_seconds, default=WALL_LIMIT,
                        help=f"wall seconds per episode before it counts as a hang "
                             f"(default {WALL_LIMIT:g})")
    args = parser.parse_args(argv)
    allocators = args.allocators or distributed_allocators()
    start = time.perf_counter()
    counts: dict[str, int] = defaultdict(int)
    settings, used, failed = set(), set(), []
    steps = []
    share: dict[str, float] = defaultdict(float)  # allocator -> largest budget share
    held: dict[str, int] = defaultdict(int)  # allocator -> episodes with messages held back
    for i, outcome in enumerate(fuzz(args.episodes, args.seed, allocators, args.ideal,
                                     args.wall_limit)):
        counts["episodes"] += 1
        used.add(outcome.case.allocator)
        settings.add(outcome.case.setting())
        if outcome.skipped:
            counts["skipped"] += 1
        elif outcome.problems:
            failed.append(outcome)
        else:
            steps.append(outcome.steps)
            name = outcome.case.allocator
            share[name] = max(share[name], outcome.budget_share)
            held[name] += outcome.held_back > 0
        if (i + 1) % 250 == 0:
            print(f"... {i + 1} episodes, {len(failed)} failures, "
                  f"{time.perf_counter() - start:.0f} s", flush=True)
    print(f"episodes {counts['episodes']}, allocators {len(used)} ({', '.join(sorted(used))}), "
          f"settings {len(settings)}, skipped {counts['skipped']} (ConfigError at "
          f"construction), failures {len(failed)}; most steps in an episode "
          f"{max(steps, default=0)}; {time.perf_counter() - start:.0f} s", flush=True)
    print("largest share of a window budget used: " + ", ".join(
        f"{name} {share[name]:.2f}" for name in sorted(share)) + "; episodes with messages "
          "held back by a budget: " + ", ".join(f"{name} {held[name]}" for name in sorted(share)),
          flush=True)
    for outcome in failed:
        print(f"FAILED {outcome.case}", flush=True)
        for problem in outcome.problems:
            print(f"    {problem}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

