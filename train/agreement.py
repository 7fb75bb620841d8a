"""How far the teacher's labels are a function of the board alone: its plan heads against
those of copies of it at the same state.

    python -m train.agreement [--teacher NAME] [--robots 5,10] [--tasks 12,24]
                              [--episodes 3] [--copies 2] [--seed 5]

The teacher acts through whole episodes on generated worlds (kinematic, as the recipe's BC
stage). At every decision with two or more deciding robots, its labels (its claims and plan
heads, :func:`train.distill.teacher_labels`, as the recipe labels) are compared with those
of ``copies`` copies of it taken at that state, each reset with another seed:

- **kept**: the copy keeps the teacher's plan (lookahead's ``plan``) and only its annealing
  draws differ;
- **fresh**: the copy starts with no plan, so it builds and anneals a new one, as a planner
  without memory of its earlier decisions would (``lookahead[replan=always]``), and as a
  network that sees only the present board must.

It prints the share of equal labels per team size and task count. A teacher whose labels
depend on the state alone (``greedy``) agrees with itself fully; where "fresh" agrees much
less than "kept", the labels depend on the plan the teacher carried from earlier decisions,
which no observation of the board contains.
"""

from __future__ import annotations

import argparse
import copy
from collections.abc import Sequence

import numpy as np

from baselines.cli_types import positive_int
from policies import TeamSpec, apply_decision, make_allocator, reset_options
from policies.common.snapshot import snapshot
from policies.rollout import with_boards

from .cli import parse_counts
from .distill import TEACHER, teacher_labels
from .set_env import decision_rows
from .vec_env import make_samplers

__all__ = ["agreement", "main"]


def agreement(teacher: str, robots: int, tasks: int, episodes: int, seed: int = 5,
              copies: int = 2) -> dict[str, float]:
    """The share of the teacher's labels that its ``copies`` kept-plan and fresh copies give
    too (keys ``kept``, ``fresh``), over ``episodes`` episodes at ``robots`` x ``tasks``
    seeded from ``seed``; ``labels``: the comparisons made (labels x copies)."""
    if episodes < 1 or copies < 1:
        raise ValueError(f"episodes and copies must be at least 1, got {episodes}, {copies}")
    sampler = make_samplers((robots,), (tasks,), None)[0]
    rng = np.random.default_rng(seed)
    same = {"kept": 0, "fresh": 0}
    total = 0
    for _ in range(episodes):
        env = sampler.make(rng, observation="none", motion="kinematic")
        actor = make_allocator(teacher)
        ep_seed = int(rng.integers(2**31 - 1))
        observations, infos = env.reset(seed=ep_seed, options=reset_options(actor) or None)
        team = TeamSpec.from_env(env)
        actor.reset(team, seed=ep_seed)
        agents = tuple(env.possible_agents)
        step = 0
        while env.agents:
            boards = with_boards(env, infos)
            rows = decision_rows(snapshot(agents, observations, boards))
            others: dict[str, list[np.ndarray]] = {"kept": [], "fresh": []}
            if len(rows) >= 2:
                for c in range(copies):
                    other_seed = ep_seed + 1_000 * (step + 1) + c
                    for how in others:
                        twin = copy.deepcopy(actor)
                        plan = getattr(twin, "plan", None)
                        twin.reset(team, seed=other_seed)  # another seed; no plan
                        if how == "kept" and plan is not None:
                            twin.plan = plan
                        others[how].append(teacher_labels(
                            twin, twin.decide(observations, boards), agents, rows))
            decision = actor.decide(observations, boards)
            if len(rows) >= 2:
                mine = teacher_labels(actor, decision, agents, rows)
                for how, labels in others.items():
                    same[how] += sum(int((lab == mine).sum()) for lab in labels)
                total += copies * len(rows)
            observations, _, _, _, infos = apply_decision(env, decision)
            step += 1
        env.close()
    return {"kept": same["kept"] / max(total, 1), "fresh": same["fresh"] / max(total, 1),
            "labels": float(total)}


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.agreement", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--teacher", default=TEACHER)
    p.add_argument("--robots", type=parse_counts, default="5,10")
    p.add_argument("--tasks", type=parse_counts, default="12,24")
    p.add_argument("--episodes", type=positive_int, default=3)
    p.add_argument("--copies", type=positive_int, default=2)
    p.add_argument("--seed", type=int, default=5)
    args = p.parse_args(argv)
    try:  # a bad name: refused before any episode
        make_allocator(args.teacher)
    except ValueError as exc:
        p.error(f"--teacher {args.teacher!r}: {exc}")
    print(f"teacher {args.teacher}, {args.episodes} episodes per point, {args.copies} copies, "
          f"seed {args.seed}, kinematic")
    print("| robots | tasks | labels compared | kept plan | fresh plan |")
    print("|---|---|---|---|---|")
    for r in args.robots:
        for t in args.tasks:
            a = agreement(args.teacher, r, t, args.episodes, args.seed, args.copies)
            print(f"| {r} | {t} | {int(a['labels'])} | {a['kept']:.3f} | {a['fresh']:.3f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
