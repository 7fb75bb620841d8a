"""The experiment grid (thesis 4.3): allocators x robot counts x task tiers x worlds.

A :class:`GridSpec` says what to run; :func:`expand` turns it into one :class:`RunSpec` per
episode. Every team of a given size starts at the same default deployment
(:mod:`mrta_env.sim.deployment`), and the same worlds serve every allocator and robot count.
The episode seed depends on the grid seed, the robot count, the tier and the world, not on
the allocator or the scenario axes (:mod:`baselines.axes`: motion, coordination, radio,
failures), so all allocators and settings see the same episode.

Allocators are named as :func:`policies.make_allocator` takes them, variants included
(``"spatial_queue[matrix=own]"``); a grid keeps each in its canonical form
(:func:`policies.canonical_name`: options sorted, defaults dropped), so one configuration has
one name and one run key. The thesis grid runs the thesis's four and the online Hungarian
(their defaults follow the thesis's text), the look-ahead planner (:mod:`policies.lookahead`)
and :data:`policies.VARIANTS`, the other readings.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mrta_env.config import COORDINATION_MODES, motion_names
from mrta_env.sim.taskfile import read_task_file
from mrta_env.worlds import find_worlds, parse_world_name
from policies import GRID, VARIANTS, canonical_name, make_allocator, spec
from policies.variants import parse_name, split_names

from . import axes as ax
from .axes import DEFAULT_FAILURE_TIME, Setting
from .fingerprint import (  # noqa: F401  (re-exported: the grid's public names)
    FINGERPRINT_MODULES,
    FINGERPRINT_PACKAGES,
    FINGERPRINT_SUFFIXES,
    NOT_IN_KEY,
    code_fingerprint,
    file_hash,
    fingerprint_files,
    options_digest,
    source_root,
)

ROBOTS = (5, 10, 15, 20)
TASKS = (6, 12, 18, 24)
GRIDS: dict[str, dict[str, Any]] = {
    "small": {"policies": GRID, "robots": (5, 10), "tasks": (6, 12), "worlds": 2},
    "thesis": {"policies": (*GRID, "lookahead", *VARIANTS), "robots": ROBOTS, "tasks": TASKS,
               "worlds": 10},
}


@dataclass(frozen=True)
class GridSpec:
    """What to run. ``policies``: allocator names, variants included (kept in canonical
    form); ``worlds`` is the number of worlds per tier (the first ones by index);
    ``worlds_dir`` None means the shipped worlds; ``env`` holds extra
    :class:`mrta_env.EnvConfig` keys (for example ``{"max_time": 900}``) given to every run;
    ``options`` constructor options per allocator name.

    The scenario axes (:mod:`baselines.axes`), each a list of values run as a cartesian
    product with the rest: ``motion`` (``physics``, ``kinematic``), ``coordination``
    (``ideal``, ``distributed``: every allocator needs a distributed protocol),
    ``radio_loss`` (probabilities in [0, 1)), ``radio_latency`` (s), ``radio_range`` (m,
    None: unlimited) and ``failures`` (robots 1 .. k fail at ``failure_time`` s). Their
    defaults leave a run, its key and the grid's :meth:`identity` as they were before the
    axes existed."""

    policies: tuple[str, ...] = GRID
    robots: tuple[int, ...] = ROBOTS
    tasks: tuple[int, ...] = TASKS
    worlds: int = 10
    worlds_dir: str | None = None
    seed: int = 0
    env: Mapping[str, Any] = field(default_factory=dict)
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    motion: tuple[str, ...] = ("physics",)
    coordination: tuple[str, ...] = ("ideal",)
    radio_loss: tuple[float, ...] = (0.0,)
    radio_latency: tuple[float, ...] = (0.0,)
    radio_range: tuple[float | None, ...] = (None,)
    failures: tuple[int, ...] = (0,)
    failure_time: float = DEFAULT_FAILURE_TIME

    def __post_init__(self) -> None:
        if not self.policies:
            raise ValueError("a grid needs at least one policy")
        names = tuple(_canonical(n) for n in self.policies)
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"allocators listed twice (in canonical form): {twice}")
        object.__setattr__(self, "policies", names)
        object.__setattr__(self, "options", {_canonical(k): v for k, v in self.options.items()})
        for name, values in (("robots", self.robots), ("tasks", self.tasks)):
            if not values or any(int(v) < 1 for v in values):
                raise ValueError(f"{name} must be a non-empty list of positive integers, "
                                 f"got {list(values)}")
            if len(set(values)) != len(values):
                raise ValueError(f"{name} lists a value more than once: {list(values)}")
        if self.worlds < 1:
            raise ValueError(f"worlds must be >= 1, got {self.worlds}")
        for key in ("num_robots", "task_file", "tasks"):
            if key in self.env:
                raise ValueError(f"env override {key!r} is set by the grid itself")
        unknown = sorted(set(self.options) - set(self.policies))
        if unknown:
            raise ValueError(f"allocator options for {unknown}, which the grid does not run")
        self._check_axes()

    def _check_axes(self) -> None:
        """Normalise and check the axes (:class:`baselines.axes.AxisError` naming the
        field)."""
        set_ = object.__setattr__
        set_(self, "motion", ax.check_choices("motion", self.motion, motion_names()))
        set_(self, "coordination", ax.check_choices("coordination", self.coordination,
                                                    COORDINATION_MODES))
        set_(self, "radio_loss", ax.check_loss(self.radio_loss))
        set_(self, "radio_latency", ax.check_latency(self.radio_latency))
        set_(self, "radio_range", ax.check_range(self.radio_range))
        set_(self, "failures", ax.check_failures(self.failures, self.robots))
        set_(self, "failure_time", ax.check_failure_time(self.failure_time))
        taken = ax.env_conflicts(self.env)
        if taken:
            raise ValueError(f"env override(s) {', '.join(taken)} are set by the grid's axes "
                             "(motion, coordination, radio_loss, radio_latency, radio_range, "
                             "failures); give them there")
        if "distributed" in self.coordination:
            lacking = [n for n in self.policies if not ax.has_protocol(n)]
            if lacking:
                raise ax.AxisError("coordination", f"distributed needs allocators with a "
                                   f"distributed protocol; {', '.join(lacking)} has none (it "
                                   "runs only with coordination ideal): leave it out of the "
                                   "policies or evaluate it in a grid of its own")

    def settings(self) -> list[Setting]:
        """Every combination of the axes (:func:`baselines.axes.settings`)."""
        return ax.settings(self.motion, self.coordination, self.radio_loss,
                           self.radio_latency, self.radio_range, self.failures,
                           self.failure_time)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (lists instead of tuples)."""
        d = asdict(self)
        for key in ("policies", "robots", "tasks", *ax.AXES):
            d[key] = list(d[key])
        d["env"] = dict(self.env)
        d["options"] = {k: dict(v) for k, v in self.options.items()}
        return d

    def identity(self) -> dict[str, Any]:
        """:meth:`to_dict` without the allocator options that do not change a result
        (:data:`NOT_IN_KEY`) and without the axes at their defaults (so that a grid that
        does not use them is the grid it was before they existed): what makes two grids the
        same grid."""
        return grid_identity(self.to_dict())


def grid_identity(d: Mapping[str, Any]) -> dict[str, Any]:
    """The identity (:meth:`GridSpec.identity`) of a grid given as :meth:`GridSpec.to_dict`
    gives it, for example read back from a ``config.json``, older ones (without the axes)
    included."""
    out = dict(d)
    out["options"] = {name: {k: v for k, v in opts.items() if k not in NOT_IN_KEY}
                      for name, opts in dict(out.get("options", {})).items()}
    for axis in ax.AXES:
        if axis in out and list(out[axis]) == [ax.DEFAULTS[axis]]:
            del out[axis]
    if "failure_time" in out and ("failures" not in out
                                  or out["failure_time"] == DEFAULT_FAILURE_TIME):
        del out["failure_time"]
    return out


def named_grid(name: str, **overrides: Any) -> GridSpec:
    """The ``small`` or ``thesis`` grid, with fields replaced by ``overrides`` (None: keep)."""
    if name not in GRIDS:
        raise ValueError(f"unknown grid {name!r}; expected one of {', '.join(GRIDS)}")
    values = dict(GRIDS[name])
    values.update({k: v for k, v in overrides.items() if v is not None})
    for key in ("policies", "robots", "tasks"):
        values[key] = tuple(values[key])
    return GridSpec(**values)


@dataclass(frozen=True)
class RunSpec:
    """One episode: ``allocator`` with ``robots`` robots on world file ``world_file``
    (``tasks`` tasks, index ``world`` in its tier), reset with ``seed``. ``task_specs`` holds
    the file's tasks, so that a worker on another machine (Ray) needs no access to the file.
    ``options`` go to the allocator's constructor (for example ``{"path": "model.zip"}`` for
    ``learned``); ``options_hash`` identifies them and the content of any file they name.
    """

    allocator: str
    robots: int
    tasks: int
    world: int
    world_file: str
    world_hash: str
    seed: int
    env: Mapping[str, Any] = field(default_factory=dict)
    code: str = ""
    task_specs: tuple[Any, ...] = ()
    options: Mapping[str, Any] = field(default_factory=dict)
    options_hash: str = ""
    setting: Setting = field(default_factory=Setting)

    def run_env(self) -> dict[str, Any]:
        """The env overrides of the run: the grid's ``env`` with the setting's axes."""
        return self.setting.env(self.env)

    @property
    def key(self) -> str:
        """A file-name-safe identity: the same key means the same episode. A variant's name
        is written ``base~key=value~...`` (no brackets or commas in file names). The
        scenario axes add :meth:`baselines.axes.Setting.key_suffix` (nothing at their
        defaults)."""
        extra = ""
        if self.env:
            blob = repr(sorted(self.env.items())).encode()
            extra = "-e" + hashlib.sha1(blob).hexdigest()[:8]
        code = f"-c{self.code[:8]}" if self.code else ""
        opts = f"-o{self.options_hash[:8]}" if self.options_hash else ""
        return (f"{key_name(self.allocator)}-r{self.robots:02d}-t{self.tasks:02d}"
                f"-w{self.world:02d}"
                f"-s{self.seed}-{self.world_hash}{extra}{self.setting.key_suffix()}"
                f"{opts}{code}")


def _canonical(name: str) -> str:
    """:func:`policies.canonical_name`; a name it cannot read stays as it is (its runs
    become error rows that say why, as for any allocator that fails)."""
    try:
        return canonical_name(name)
    except (TypeError, ValueError):
        return name.strip()


def check_allocator(name: str) -> str:
    """The canonical form of ``name`` once an allocator of that name and options could be
    built (a learned one is not: that would load its model); ValueError naming what is
    wrong."""
    try:
        canonical = canonical_name(name)
        if spec(canonical).kind != "learned":
            make_allocator(canonical)
    except TypeError as exc:
        raise ValueError(str(exc)) from None
    return canonical


def key_name(allocator: str) -> str:
    """The allocator part of a run key: the name itself, or for a variant
    ``base~key=value~key=value`` (``spatial_queue[matrix=own]`` -> ``spatial_queue~matrix=own``;
    characters other than letters, digits and ``_.=~-`` in a malformed name become ``_``)."""
    try:
        base, options = parse_name(allocator)
    except ValueError:
        return re.sub(r"[^A-Za-z0-9_.=~-]", "_", allocator)
    return "~".join([base, *(f"{k}={v}" for k, v in sorted(options.items()))])


def episode_seed(base: int, robots: int, tasks: int, world: int) -> int:
    """The reset seed of one grid point and world (the same for every allocator)."""
    state = np.random.SeedSequence([int(base), int(robots), int(tasks), int(world)])
    return int(state.generate_state(1)[0])


def select_worlds(spec: GridSpec) -> dict[int, list[Path]]:
    """The first ``spec.worlds`` world files of each tier in ``spec.tasks``."""
    try:
        found = find_worlds(spec.worlds_dir, spec.tasks)
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"{exc} (task tiers --tasks, worlds --worlds-dir)") from None
    chosen = {}
    for n, paths in found.items():
        if len(paths) < spec.worlds:
            where = spec.worlds_dir or "the shipped worlds"
            raise FileNotFoundError(f"{where} has {len(paths)} worlds with {n} tasks, "
                                    f"{spec.worlds} asked for (worlds per tier, --worlds)")
        chosen[n] = paths[: spec.worlds]
    return chosen


def expand(spec: GridSpec, code: str | None = None) -> list[RunSpec]:
    """Every run of the grid, largest teams and task loads first (better load balance),
    each world under every setting of the axes (:meth:`GridSpec.settings`) with the same
    seed. ``code``: the code fingerprint for the keys (None: :func:`code_fingerprint`)."""
    code = code_fingerprint() if code is None else code
    worlds = select_worlds(spec)
    options = {name: dict(spec.options.get(name, {})) for name in spec.policies}
    options_hash = {name: options_digest(opts) for name, opts in options.items()}
    contents: dict[Path, tuple[Any, ...]] = {}
    settings = spec.settings()
    runs = []
    for m in sorted(spec.robots, reverse=True):
        for n in sorted(spec.tasks, reverse=True):
            for k, path in enumerate(worlds[n]):
                parsed = parse_world_name(path)
                index = parsed[1] if parsed else k
                digest = file_hash(path)
                seed = episode_seed(spec.seed, m, n, index)
                tasks = contents.setdefault(path, tuple(read_task_file(path)))
                for setting in settings:
                    for name in spec.policies:
                        runs.append(RunSpec(name, int(m), int(n), index, str(path), digest,
                                            seed, dict(spec.env), code, tasks, options[name],
                                            options_hash[name], setting))
    return runs


def parse_int_list(text: str) -> tuple[int, ...]:
    """``"5,10"`` -> ``(5, 10)``; ValueError naming what was expected."""
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"expected comma-separated positive integers such as 5,10, got "
                         f"{text!r}") from None
    if not values or any(v < 1 for v in values):
        raise ValueError(f"expected comma-separated positive integers such as 5,10, got "
                         f"{text!r}")
    twice = sorted({v for v in values if values.count(v) > 1})
    if twice:
        raise ValueError(f"{', '.join(map(str, twice))} given more than once in {text!r}")
    return values


def parse_name_list(text: str, known: Sequence[str]) -> tuple[str, ...]:
    """``"greedy,spatial_queue[matrix=own]"`` -> canonical names (commas inside brackets stay
    with their name), each a name of ``known`` or a variant of one with options its
    constructor takes; ValueError naming what is wrong."""
    names = split_names(text)
    if not names:
        raise ValueError(f"expected comma-separated policy names from {', '.join(known)}; "
                         f"got {text!r}")
    out = []
    for name in names:
        base = parse_name(name)[0]
        if base not in known:
            raise ValueError(f"expected comma-separated policy names from {', '.join(known)} "
                             f"(or variants such as spatial_queue[matrix=own]); got {name!r}")
        out.append(check_allocator(name))
    return tuple(out)


def task_list_runs(allocator: str, robots: int, worlds: Mapping[str, Sequence[Any]],
                   seed: int = 0, env: Mapping[str, Any] | None = None,
                   options: Mapping[str, Any] | None = None, code: str = ""
                   ) -> list[RunSpec]:
    """One run of ``allocator`` with ``robots`` robots per task list of ``worlds`` (a label ->
    list of :class:`mrta_env.TaskSpec`), each reset with ``seed``: generated worlds (training
    validation, for example) go through the same runner as the grid's task files."""
    runs = []
    opts = dict(options or {})
    digest = options_digest(opts)
    for index, (label, tasks) in enumerate(worlds.items()):
        specs = tuple(tasks)
        world_hash = hashlib.sha1(repr(specs).encode()).hexdigest()[:10]
        runs.append(RunSpec(allocator, int(robots), len(specs), index, label, world_hash,
                            int(seed), dict(env or {}), code, specs, opts, digest))
    return runs
