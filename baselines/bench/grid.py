"""``mrta bench grid``: a grid evaluated by this code beside the same grid evaluated by another
git revision of mrta, in one run, and their rows compared field by field.

Each side runs the sweep, ``baselines.runner.run_grid(grid, folder, jobs=1, backend="serial")``
(the runs, their shards, ``runs.csv``: the rows), then ``baselines.evaluate.write_outputs`` (the
summary, the figures, the report), timed apart, in a fresh subprocess with one BLAS thread, its
package tree first on ``PYTHONPATH``: this checkout, and ``--against`` (default :data:`BEFORE`,
the last commit before the plug-in structure of issue 30) exported with ``git archive`` into a
temporary folder. The two sides alternate ``--repeats`` times; the medians of their wall and CPU
times, the sweep's and the whole evaluation's, and the ratios old / new are printed, then every
row of the two ``runs.csv`` is compared column by column but for the run key (it holds the code
fingerprint) and the wall and CPU times.

The default grid is the kinematic thesis grid of the nine allocators other than lookahead
(9 x 16 points x 10 worlds, 1,440 runs): about a minute a side. ``--worlds 2`` for a quick
look. Needs a git checkout of mrta (``git`` on the PATH).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["BEFORE", "NINE", "compare_rows", "main"]

BEFORE = "b51e4ed"  # main before issue 30 (allocators, coordination and motion as plug-ins)
NINE = ("spatial_queue", "greedy", "auction", "hungarian", "hungarian_online",
        "spatial_queue[matrix=own]", "spatial_queue[retire=at_end]",
        "greedy[retire=when_useless]", "auction[retire=when_useless]")
NOT_COMPARED = ("key", "wall_time", "cpu_time")
ROOT = Path(__file__).resolve().parents[2]  # the checkout this module runs from

DRIVER = """
import json, sys, time
from pathlib import Path
from baselines.evaluate import write_outputs
from baselines.grid import named_grid
from baselines.runner import run_grid
args = json.loads(sys.argv[1])
spec = named_grid("thesis", policies=tuple(args["policies"]), worlds=args["worlds"],
                  motion=tuple(args["motion"]))
wall, cpu = time.perf_counter(), time.process_time()
run_grid(spec, args["out"], jobs=1, backend="serial", progress=False)
sweep_wall, sweep_cpu = time.perf_counter() - wall, time.process_time() - cpu
write_outputs(Path(args["out"]) / "runs.csv", Path(args["out"]))
print(json.dumps({"sweep_wall": sweep_wall, "sweep_cpu": sweep_cpu,
                  "wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}))
"""


def export(revision: str, into: Path) -> Path:
    """The package trees of ``revision`` of this checkout's git history, written into
    ``into`` (``git archive``); ValueError naming the revision when git cannot."""
    into.mkdir(parents=True, exist_ok=True)
    try:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", revision],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True,
                       capture_output=True)
    except (OSError, subprocess.CalledProcessError) as exc:
        detail = getattr(exc, "stderr", b"") or b""
        raise ValueError(f"cannot export revision {revision!r} of {ROOT} with git "
                         f"({detail.decode(errors='replace').strip() or exc})") from None
    return into


def evaluate_side(tree: Path, out: Path, grid: dict[str, Any]) -> dict[str, float]:
    """Wall and CPU time (s) of one evaluation of ``grid`` by the package ``tree`` into
    ``out`` (a fresh subprocess, one BLAS thread)."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, "-c", DRIVER, json.dumps({**grid, "out": str(out)})],
                          env=env, capture_output=True, text=True, cwd=str(tree))
    if done.returncode != 0:
        raise RuntimeError(f"the evaluation by {tree} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def compare_rows(a: Path, b: Path) -> list[str]:
    """The differences between two ``runs.csv`` files (rows matched by allocator, grid point,
    world, seed and setting), every column but :data:`NOT_COMPARED`; empty when equal."""
    def rows(path: Path) -> dict[tuple, dict[str, str]]:
        with path.open(newline="", encoding="utf-8") as f:
            out = {}
            for row in csv.DictReader(f):
                ident = tuple(row[c] for c in ("allocator", "robots", "tasks", "world", "seed",
                                               "motion", "coordination", "radio_loss",
                                               "radio_latency", "radio_range", "failures")
                              if c in row)
                out[ident] = row
            return out

    left, right = rows(a), rows(b)
    problems = [f"run {k} only in {a}" for k in sorted(set(left) - set(right))]
    problems += [f"run {k} only in {b}" for k in sorted(set(right) - set(left))]
    for ident in sorted(set(left) & set(right)):
        for column in sorted(set(left[ident]) | set(right[ident])):
            if column in NOT_COMPARED:
                continue
            x, y = left[ident].get(column), right[ident].get(column)
            if x != y:
                problems.append(f"run {ident}: {column} {x!r} != {y!r}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mrta bench grid", description=__doc__.split("\n")[0])
    parser.add_argument("--against", default=BEFORE,
                        help=f"git revision to compare with (default {BEFORE})")
    parser.add_argument("--policies", default=",".join(NINE),
                        help="comma-separated allocators (default: the nine without lookahead)")
    parser.add_argument("--worlds", type=int, default=10, help="worlds per tier (default 10)")
    parser.add_argument("--motion", default="kinematic", help="motion model(s), comma-separated")
    parser.add_argument("--repeats", type=int, default=3, help="evaluations per side (default 3)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or not 1 <= args.worlds <= 10:
        parser.error("--repeats must be >= 1 and --worlds in 1..10")
    from policies.variants import split_names

    grid = {"policies": list(split_names(args.policies)), "worlds": args.worlds,
            "motion": args.motion.split(",")}
    times: dict[str, list[dict[str, float]]] = {"old": [], "new": []}
    with tempfile.TemporaryDirectory(prefix="mrta-bench-grid-") as tmp:
        tmp_path = Path(tmp)
        try:
            old_tree = export(args.against, tmp_path / "old")
        except ValueError as exc:
            print(f"mrta bench grid: {exc}", file=sys.stderr)
            return 2
        for k in range(args.repeats):
            for side, tree in (("old", old_tree), ("new", ROOT))[:: 1 if k % 2 == 0 else -1]:
                times[side].append(evaluate_side(tree, tmp_path / f"{side}{k}", grid))
        problems = compare_rows(tmp_path / "old0" / "runs.csv", tmp_path / "new0" / "runs.csv")
        with (tmp_path / "new0" / "runs.csv").open(encoding="utf-8") as f:
            runs = sum(1 for _ in f) - 1
    keys = ("sweep_wall", "sweep_cpu", "wall", "cpu")
    med = {side: {key: statistics.median(t[key] for t in times[side]) for key in keys}
           for side in times}
    print(f"grid: {len(grid['policies'])} allocators x 16 points x {args.worlds} worlds x "
          f"{', '.join(grid['motion'])} = {runs} runs; {args.repeats} evaluations a side, "
          "alternating; serial, one BLAS thread")
    for side, label in (("old", args.against), ("new", "this checkout")):
        walls = ", ".join(f"{t['sweep_wall']:.1f}" for t in times[side])
        print(f"{side} ({label}): the sweep (runs to runs.csv) median wall "
              f"{med[side]['sweep_wall']:.1f} s, CPU {med[side]['sweep_cpu']:.1f} s (walls "
              f"{walls} s); with the summary, figures and report wall {med[side]['wall']:.1f} "
              f"s, CPU {med[side]['cpu']:.1f} s")
    print(f"rows: {'identical' if not problems else f'{len(problems)} differences'} (every "
          f"column but {', '.join(NOT_COMPARED)})")
    for line in problems[:20]:
        print("  " + line)
    print(f"old/new sweep ratio: wall {med['old']['sweep_wall'] / med['new']['sweep_wall']:.2f}, "
          f"CPU {med['old']['sweep_cpu'] / med['new']['sweep_cpu']:.2f}; whole evaluation: wall "
          f"{med['old']['wall'] / med['new']['wall']:.2f}, CPU "
          f"{med['old']['cpu'] / med['new']['cpu']:.2f}")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
