"""The experiment grid (thesis 4.3): allocators x robot counts x task tiers x worlds.

A :class:`GridSpec` says what to run; :func:`expand` turns it into one :class:`RunSpec` per
episode. Every team of a given size starts at the same default deployment
(:mod:`mrta_env.deployment`), and the same worlds serve every allocator and robot count. The
episode seed depends on the grid seed, the robot count, the tier and the world, not on the
allocator, so all allocators see the same episode.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .worlds import find_worlds, parse_world_name

SCRIPTED = ("spatial_queue", "greedy", "auction", "hungarian", "hungarian_online")
ROBOTS = (5, 10, 15, 20)
TASKS = (6, 12, 18, 24)
GRIDS: dict[str, dict[str, Any]] = {
    "small": {"policies": SCRIPTED, "robots": (5, 10), "tasks": (6, 12), "worlds": 2},
    "thesis": {"policies": SCRIPTED, "robots": ROBOTS, "tasks": TASKS, "worlds": 10},
}


@dataclass(frozen=True)
class GridSpec:
    """What to run. ``worlds`` is the number of worlds per tier (the first ones by index);
    ``worlds_dir`` None means the shipped worlds; ``env`` holds extra
    :class:`mrta_env.EnvConfig` keys (for example ``{"max_time": 900}``) given to every run."""

    policies: tuple[str, ...] = SCRIPTED
    robots: tuple[int, ...] = ROBOTS
    tasks: tuple[int, ...] = TASKS
    worlds: int = 10
    worlds_dir: str | None = None
    seed: int = 0
    env: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.policies:
            raise ValueError("a grid needs at least one policy")
        for name, values in (("robots", self.robots), ("tasks", self.tasks)):
            if not values or any(int(v) < 1 for v in values):
                raise ValueError(f"{name} must be a non-empty list of positive integers, "
                                 f"got {list(values)}")
        if self.worlds < 1:
            raise ValueError(f"worlds must be >= 1, got {self.worlds}")
        for key in ("num_robots", "task_file", "tasks"):
            if key in self.env:
                raise ValueError(f"env override {key!r} is set by the grid itself")

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (lists instead of tuples)."""
        d = asdict(self)
        for key in ("policies", "robots", "tasks"):
            d[key] = list(d[key])
        d["env"] = dict(self.env)
        return d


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

    @property
    def key(self) -> str:
        """A file-name-safe identity: the same key means the same episode."""
        extra = ""
        if self.env:
            blob = repr(sorted(self.env.items())).encode()
            extra = "-e" + hashlib.sha1(blob).hexdigest()[:8]
        code = f"-c{self.code[:8]}" if self.code else ""
        return (f"{self.allocator}-r{self.robots:02d}-t{self.tasks:02d}-w{self.world:02d}"
                f"-s{self.seed}-{self.world_hash}{extra}{code}")


def code_fingerprint() -> str:
    """SHA-1 (12 hex digits) of the mrta version and of the env's and the allocators' source
    and model files: runs of other code get other keys."""
    import mrta_env
    import policies

    digest = hashlib.sha1(mrta_env.__version__.encode())
    for package in (mrta_env, policies):
        root = Path(package.__file__).parent
        for path in sorted(p for p in root.rglob("*") if p.is_file()
                           and p.suffix in (".py", ".zip", ".json")):
            digest.update(str(path.relative_to(root)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def file_hash(path: str | os.PathLike[str]) -> str:
    """First 10 hex digits of the SHA-1 of a file's bytes."""
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:10]


def episode_seed(base: int, robots: int, tasks: int, world: int) -> int:
    """The reset seed of one grid point and world (the same for every allocator)."""
    state = np.random.SeedSequence([int(base), int(robots), int(tasks), int(world)])
    return int(state.generate_state(1)[0])


def select_worlds(spec: GridSpec) -> dict[int, list[Path]]:
    """The first ``spec.worlds`` world files of each tier in ``spec.tasks``."""
    found = find_worlds(spec.worlds_dir, spec.tasks)
    chosen = {}
    for n, paths in found.items():
        if len(paths) < spec.worlds:
            where = spec.worlds_dir or "the shipped worlds"
            raise FileNotFoundError(f"{where} has {len(paths)} worlds with {n} tasks, "
                                    f"{spec.worlds} asked for")
        chosen[n] = paths[: spec.worlds]
    return chosen


def expand(spec: GridSpec, code: str | None = None) -> list[RunSpec]:
    """Every run of the grid, largest teams and task loads first (better load balance).
    ``code``: the code fingerprint for the keys (None: :func:`code_fingerprint`)."""
    code = code_fingerprint() if code is None else code
    from mrta_env.taskfile import read_task_file

    worlds = select_worlds(spec)
    contents: dict[Path, tuple[Any, ...]] = {}
    runs = []
    for m in sorted(spec.robots, reverse=True):
        for n in sorted(spec.tasks, reverse=True):
            for k, path in enumerate(worlds[n]):
                parsed = parse_world_name(path)
                index = parsed[1] if parsed else k
                digest = file_hash(path)
                seed = episode_seed(spec.seed, m, n, index)
                tasks = contents.setdefault(path, tuple(read_task_file(path)))
                for name in spec.policies:
                    runs.append(RunSpec(name, int(m), int(n), index, str(path), digest, seed,
                                        dict(spec.env), code, tasks))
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
    return values


def parse_name_list(text: str, known: Sequence[str]) -> tuple[str, ...]:
    """``"greedy,auction"`` -> names, each checked against ``known``."""
    names = tuple(v.strip() for v in text.split(",") if v.strip())
    unknown = [n for n in names if n not in known]
    if not names or unknown:
        raise ValueError(f"expected comma-separated policy names from {', '.join(known)}; "
                         f"got {text!r}")
    return names
