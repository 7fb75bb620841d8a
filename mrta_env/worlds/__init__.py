"""The thesis's worlds (section 4.3): tiers of 6, 12, 18 and 24 tasks, 10 worlds per tier.

Coordinates to the hundredths, at least 1 m from the walls of the 20 x 20 m arena, tasks at
least 2 m apart, 3 to 5 inspections each. The 40 worlds that ship with the library (task
files ``t06_w00.csv`` ... ``t24_w09.csv`` in this package's ``data`` folder) were written by
``mrta make-worlds --seed 2013``; the same 40 serve every combination of allocator and robot
count, as in the thesis. This is their one home; every layer reaches them through
:func:`path` (one world by name) or :func:`find_worlds` (by tier):

>>> import mrta_env
>>> env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t12_w00"))

Scenario suites (issue 34): :data:`SCENARIOS` names the kinds of world beyond the thesis's,
each shipped as the thesis's 40 worlds (the same task positions and inspections, drawn from
the same seeds) with the kind's extra columns, in ``scenarios/KIND/`` (``mrta make-worlds
--scenario KIND --seed 2013``; :func:`scenario_dir`):

- ``priorities``: each task's ``priority`` drawn uniformly from :data:`PRIORITY_LEVELS`
  (1, 2, 4); run with ``objective="weighted_completion"``.
- ``deadlines``: priorities as above and an absolute ``deadline`` drawn uniformly in
  ``[DEADLINE_MIN, DEADLINE_MIN + DEADLINE_PER_TASK * n]`` s for a world of n tasks
  (60 .. 300 s for 24 tasks), rounded to 0.1 s; run with ``objective="missed_weighted"``.
- ``discovery``: the thesis worlds as they are (every task present from t = 0), run with
  ``discovery={"enabled": True}`` (:data:`SCENARIO_SETTINGS`): each task hidden until a
  robot comes within the default 2 m detection radius; ``objective="makespan"``.

- ``heterogeneous``: each task requires a sensor type drawn from :data:`SENSOR_DRAW` (none
  with probability 1/2, ``camera`` 1/4, ``thermal`` 1/4) and a total ``confidence``: a task
  that requires none needs its ``inspections - 1`` (2 to 4; a camera inspection counts 1,
  a thermal-only robot's 0.5, so weak robots call for supplemental inspections), a
  ``camera`` task 1 or 2, a ``thermal`` task 0.5, 1 or 1.5 (uniform). Run with
  ``objective="makespan"`` and the team of :func:`scenario_team` (mixed speeds and
  sensors), which every one of these worlds can complete from 5 robots up.

The extra columns come from their own child seed (``SeedSequence([seed, n, k, code])``, code 1
for priorities, 2 for deadlines, 3 for heterogeneous), so the positions stay those of the
thesis world.

Imports only :mod:`mrta_env.sim` (task files, placement rules).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..sim.placement import sample_tasks
from ..sim.taskfile import read_task_file, write_task_file

__all__ = ["DEADLINE_MIN", "DEADLINE_PER_TASK", "HETEROGENEOUS_TEAM", "PRIORITY_LEVELS",
           "SCENARIOS", "SCENARIO_SETTINGS", "SENSOR_DRAW", "SHIPPED_DIR", "SHIPPED_SEED",
           "TIERS", "WORLDS_PER_TIER", "find_worlds", "generate_worlds", "names",
           "parse_world_name", "path", "scenario_dir", "scenario_team", "world_name"]

TIERS = (6, 12, 18, 24)
WORLDS_PER_TIER = 10
SHIPPED_SEED = 2013
SHIPPED_DIR = Path(__file__).resolve().parent / "data"
_NAME = re.compile(r"^t(\d+)_w(\d+)\.csv$")

# the kinds of world of the scenario suite -> the objective they are run with
SCENARIOS: dict[str, str] = {"thesis": "makespan", "priorities": "weighted_completion",
                             "deadlines": "missed_weighted", "heterogeneous": "makespan",
                             "discovery": "makespan"}
# the settings beyond the task file that a kind's worlds are run with (EnvConfig keys)
SCENARIO_SETTINGS: dict[str, dict] = {"discovery": {"discovery": {"enabled": True}}}
PRIORITY_LEVELS = (1.0, 2.0, 4.0)
DEADLINE_MIN = 60.0  # s
DEADLINE_PER_TASK = 10.0  # s per task of the world
_SCENARIO_CODE = {"priorities": 1, "deadlines": 2, "heterogeneous": 3}
# heterogeneous worlds: the sensor type a task requires (None: any) and its probability
SENSOR_DRAW: tuple[tuple[str | None, float], ...] = ((None, 0.5), ("camera", 0.25),
                                                     ("thermal", 0.25))
# the team the heterogeneous suite runs with, robot i taking entry i mod 5: its sensor types
# and top speed (m/s); 5 robots carry 3 cameras (confidence 3 in all) and 3 thermal sensors
# (1.5), and their best sensors add up to 4
HETEROGENEOUS_TEAM: tuple[tuple[tuple[str, ...], float], ...] = (
    (("camera",), 0.5), (("camera", "thermal"), 0.4), (("thermal",), 0.5),
    (("camera",), 0.3), (("thermal", "sonar"), 0.4))


def scenario_team(kind: str, robots: int) -> dict | None:
    """The ``team`` section scenario ``kind`` runs with for ``robots`` robots (None: the
    thesis's Corobots): for ``heterogeneous``, robot i is :data:`HETEROGENEOUS_TEAM`'s entry
    i mod 5."""
    if kind not in SCENARIOS:
        raise ValueError(f"unknown scenario {kind!r}; known: {', '.join(SCENARIOS)}")
    if kind != "heterogeneous":
        return None
    picks = [HETEROGENEOUS_TEAM[i % len(HETEROGENEOUS_TEAM)] for i in range(robots)]
    return {"sensors": [list(kit) for kit, _ in picks], "speeds": [v for _, v in picks]}


def scenario_dir(kind: str) -> Path:
    """The folder of the shipped worlds of scenario ``kind`` (the thesis's: :data:`SHIPPED_DIR`)."""
    if kind not in SCENARIOS:
        raise ValueError(f"unknown scenario {kind!r}; known: {', '.join(SCENARIOS)}")
    return SHIPPED_DIR if kind == "thesis" else SHIPPED_DIR.parent / "scenarios" / kind


def _scenario_tasks(tasks: list, kind: str, seed: int, n: int, k: int) -> list:
    """``tasks`` (TaskSpecs) with the columns of scenario ``kind`` (see the module docstring)."""
    if kind not in _SCENARIO_CODE:  # no columns of its own (discovery: a setting)
        return tasks
    from dataclasses import replace

    rng = np.random.default_rng(np.random.SeedSequence([seed, n, k, _SCENARIO_CODE[kind]]))
    if kind == "heterogeneous":
        return _sensor_tasks(tasks, rng)
    priority = rng.choice(np.array(PRIORITY_LEVELS), size=len(tasks))
    deadline = np.round(rng.uniform(DEADLINE_MIN, DEADLINE_MIN + DEADLINE_PER_TASK * n,
                                    size=len(tasks)), 1)
    return [replace(t, priority=float(p),
                    deadline=float(d) if kind == "deadlines" else None)
            for t, p, d in zip(tasks, priority, deadline)]


def _sensor_tasks(tasks: list, rng: np.random.Generator) -> list:
    """The heterogeneous kind's columns (the module docstring): a sensor type and a total
    confidence per task."""
    from dataclasses import replace

    kinds = [name for name, _ in SENSOR_DRAW]
    picks = rng.choice(len(kinds), size=len(tasks), p=[p for _, p in SENSOR_DRAW])
    levels = rng.random(len(tasks))  # uniform pick among a type's confidence levels
    out = []
    for t, pick, u in zip(tasks, picks, levels):
        sensor = kinds[int(pick)]
        options = {None: (float(t.inspections - 1),), "camera": (1.0, 2.0),
                   "thermal": (0.5, 1.0, 1.5)}[sensor]
        out.append(replace(t, sensor=sensor,
                           confidence=options[min(int(u * len(options)), len(options) - 1)]))
    return out


def path(name: str) -> Path:
    """The file of the shipped world ``name`` (``"t12_w00"``, with or without ``.csv``);
    FileNotFoundError lists the names when there is no such world."""
    stem = name[:-4] if name.endswith(".csv") else name
    found = SHIPPED_DIR / f"{stem}.csv"
    if not _NAME.match(found.name) or not found.is_file():
        raise FileNotFoundError(f"no shipped world {name!r}; the shipped worlds are "
                                f"{names()[0]} .. {names()[-1]} (tNN_wKK: NN tasks, world KK)")
    return found


def names() -> list[str]:
    """Names of the shipped worlds, sorted (``t06_w00`` .. ``t24_w09``)."""
    return sorted(p.stem for p in SHIPPED_DIR.glob("*.csv") if _NAME.match(p.name))


def world_name(tasks: int, index: int) -> str:
    """File name of world ``index`` of the ``tasks`` tier, e.g. ``t06_w03.csv``."""
    return f"t{tasks:02d}_w{index:02d}.csv"


def parse_world_name(file: str | os.PathLike[str]) -> tuple[int, int] | None:
    """``(tasks, index)`` from a world file name, or None for other names."""
    match = _NAME.match(Path(file).name)
    return (int(match.group(1)), int(match.group(2))) if match else None


def generate_worlds(out_dir: str | os.PathLike[str], seed: int = SHIPPED_SEED,
                    tiers: Iterable[int] = TIERS, per_tier: int = WORLDS_PER_TIER,
                    half_extent: tuple[float, float] = (10.0, 10.0),
                    scenario: str = "thesis") -> list[Path]:
    """Write ``per_tier`` worlds for each tier into ``out_dir``; returns their paths.
    ``scenario`` (:data:`SCENARIOS`) adds that kind's columns (the module docstring).

    Each world draws from its own child of ``numpy.random.SeedSequence(seed)``, so a world
    does not change when other tiers are added. Every world is drawn before any is written,
    so a tier that cannot be placed (:class:`~mrta_env.sim.placement.PlacementError`) leaves
    ``out_dir`` untouched.
    """
    out = Path(out_dir)
    tiers = list(tiers)
    if any(int(n) < 1 for n in tiers) or per_tier < 1:
        raise ValueError(f"tiers and per_tier must be positive, got {tiers}, {per_tier}")
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; known: {', '.join(SCENARIOS)}")
    worlds = []
    for n in tiers:
        children = np.random.SeedSequence([seed, int(n)]).spawn(per_tier)
        for k, child in enumerate(children):
            tasks = sample_tasks(np.random.default_rng(child), int(n), half_extent)
            tasks = _scenario_tasks(list(tasks), scenario, seed, int(n), k)
            worlds.append((out / world_name(int(n), k), tasks))
    out.mkdir(parents=True, exist_ok=True)
    for path, tasks in worlds:
        write_task_file(path, tasks)
    return [path for path, _ in worlds]


def find_worlds(directory: str | os.PathLike[str] | None = None,
                tasks: Iterable[int] | None = None) -> dict[int, list[Path]]:
    """World files by tier, sorted by index: the shipped ones, or those in ``directory``.

    Files named ``tNN_wKK.csv`` are grouped by NN; any other ``*.csv`` goes under its task
    count as read from the file. ``tasks`` keeps only those tiers.
    """
    base = SHIPPED_DIR if directory is None else Path(directory)
    if not base.is_dir():
        raise FileNotFoundError(f"worlds directory {base} does not exist")
    found: dict[int, list[Path]] = {}
    for path in sorted(base.glob("*.csv")):
        parsed = parse_world_name(path)
        n = parsed[0] if parsed else len(read_task_file(path))
        found.setdefault(n, []).append(path)
    if tasks is not None:
        wanted = set(int(n) for n in tasks)
        missing = sorted(wanted - set(found))
        if missing:
            raise FileNotFoundError(f"no worlds with {missing} tasks in {base}")
        found = {n: p for n, p in found.items() if n in wanted}
    return dict(sorted(found.items()))
