"""Every benchmark of mrta, in one place: ``mrta bench NAME [options]`` runs one (``mrta bench
NAME --help`` for its options). Each prints what it measured side by side in one run (ratios,
not absolute times alone: the machines are shared and noisy).

| name | measures |
|------|----------|
| ``env`` | the env's physics steps per second beside raw pymunk |
| ``motion`` | kinematic against physics, the same episode, per simulated second |
| ``coordination`` | distributed against ideal coordination, wall time per episode |
| ``allocators`` | round times beside ``linear_sum_assignment``; lookahead's beside greedy's |
| ``grid`` | a grid's runs on this code beside the same runs on another git revision |
| ``step-phases`` | where a kinematic ``env.step`` spends its time |
| ``episode-hashes`` | whole-episode hashes, to check that a change moves no episode |
| ``lookahead-decisions`` | the look-ahead planner's time per decision |
| ``lookahead-targets`` | the look-ahead planner against the thesis allocators and the optima |
| ``lookahead-scale`` | the look-ahead planner at 50 to 1,000 robots beside the baselines |
| ``distributed-targets`` | the distributed mode's loss and failure targets |
| ``fmath-route`` | the physics episode with numpy's and the bit-stable transcendentals |
| ``fuzz`` | random distributed episodes checked against the world's invariants |
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence

__all__ = ["BENCHMARKS", "run"]

# name -> module of baselines.bench with main(argv) -> exit status
BENCHMARKS: dict[str, str] = {
    "env": "env", "motion": "motion", "coordination": "coordination",
    "allocators": "allocators", "grid": "grid", "step-phases": "step_phases",
    "episode-hashes": "episode_hashes", "lookahead-decisions": "lookahead_decisions",
    "lookahead-targets": "lookahead_targets", "lookahead-scale": "lookahead_scale",
    "distributed-targets": "distributed_targets",
    "fmath-route": "fmath_route", "fuzz": "fuzz",
}


def run(name: str, argv: Sequence[str]) -> int:
    """Run benchmark ``name`` with its command-line ``argv``; its exit status."""
    module = importlib.import_module(f"baselines.bench.{BENCHMARKS[name]}")
    main: Callable[[list[str]], int | None] = module.main
    return int(main(list(argv)) or 0)
