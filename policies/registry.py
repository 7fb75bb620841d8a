"""The allocator plug-ins, by name: :data:`PLUGINS` (one line per plug-in) and what is read
from their specs (:class:`~policies.spec.AllocatorSpec`).

| name | kind | what |
|------|------|------|
| ``spatial_queue`` | thesis | Algorithm 1: transition-matrix look-ahead (TM) |
| ``greedy`` | thesis | Algorithm 2: decentralized greedy (DG) |
| ``auction`` | thesis | Algorithm 3: repeated auctions after Luo 2012 (RA) |
| ``hungarian`` | thesis | 4.2.1: offline Hungarian schedules (H) |
| ``hungarian_online`` | reference | the Hungarian method re-solved at every decision |
| ``random`` | sanity | random valid claims |
| ``lookahead`` | planner | plans the rest of the episode in the kinematic model at every decision |
| ``learned`` | learned | a trained MaskablePPO policy (needs the ``train`` extra) |

:data:`THESIS` are the thesis's four, :data:`GRID` the allocators of the evaluation grids
(the specs with ``in_grid``), and :data:`VARIANTS` the other readings of the thesis's text
that the thesis grid runs beside them (each spec's ``variants``; the defaults follow the text;
see each module's docstring):

| variant | label | what changes |
|---------|-------|--------------|
| ``spatial_queue[matrix=own]`` | TM(own) | each robot's matrix leaves out the tasks it inspected |
| ``spatial_queue[retire=at_end]`` | TM(at_end) | robots run until all work is done |
| ``greedy[retire=when_useless]`` | DG(when_useless) | a robot stops when it can do nothing more |
| ``auction[retire=when_useless]`` | RA(when_useless) | a robot stops when it can do nothing more |

A name ``NAME[key=value,...]`` is a variant (:mod:`policies.variants`): its options go to the
constructor. :func:`canonical_name` gives one name per configuration.

Adding an allocator is one package under :mod:`policies` that defines ``SPEC`` and one line
in :data:`PLUGINS` (``docs/adding-an-allocator.md``); :func:`register` adds a spec at run time
(for an allocator defined outside the package).
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Mapping
from typing import Any

import numpy as np

from .common.team import DistributedTeam
from .interface import Allocator, TeamSpec
from .spec import AllocatorSpec, Style
from .variants import format_name, parse_name

__all__ = ["ALLOCATORS", "GRID", "PLUGINS", "THESIS", "VARIANTS", "allocator_stats",
           "as_distributed", "canonical_name", "check_name", "make_allocator", "make_env",
           "register", "reset_options", "spec", "spec_of", "specs", "style", "unregister"]

# the plug-ins, in the order tables and figures list them: one line each
PLUGINS: tuple[str, ...] = (
    "policies.spatial_queue",
    "policies.greedy",
    "policies.auction",
    "policies.hungarian",
    "policies.hungarian_online",
    "policies.random_claims",
    "policies.lookahead",
    "policies.learned",
)

_SPECS: dict[str, AllocatorSpec] = {}


def register(new: AllocatorSpec) -> AllocatorSpec:
    """Add ``new`` to the registry (ValueError for a name taken by another spec); returns it.
    The plug-ins of :data:`PLUGINS` are registered at import."""
    old = _SPECS.get(new.name)
    if old is not None and old is not new:
        raise ValueError(f"an allocator named {new.name!r} is registered already")
    _SPECS[new.name] = new
    return new


def unregister(name: str) -> None:
    """Remove a spec that :func:`register` added at run time (ValueError for a plug-in of
    :data:`PLUGINS` or an unknown name)."""
    if name not in _SPECS:
        raise ValueError(f"no allocator named {name!r} is registered")
    if name in _BUILT_IN:
        raise ValueError(f"{name} is a plug-in of policies.registry.PLUGINS")
    del _SPECS[name]


for _module in PLUGINS:
    register(importlib.import_module(_module).SPEC)
_BUILT_IN = frozenset(_SPECS)

THESIS: tuple[str, ...] = tuple(n for n, s in _SPECS.items() if s.kind == "thesis")
GRID: tuple[str, ...] = tuple(n for n, s in _SPECS.items() if s.in_grid)
ALLOCATORS: tuple[str, ...] = tuple(_SPECS)
VARIANTS: tuple[str, ...] = tuple(v for s in _SPECS.values() for v in s.variants)


def specs() -> tuple[AllocatorSpec, ...]:
    """Every registered spec, in registration order."""
    return tuple(_SPECS.values())


def spec(name: str) -> AllocatorSpec:
    """The spec of allocator ``name`` (plain or a variant); ValueError for an unknown one."""
    base, _ = parse_name(name)
    found = _SPECS.get(base)
    if found is None:
        raise ValueError(f"unknown allocator {base!r}; known: {', '.join(_SPECS)}")
    return found


def spec_of(allocator: Any) -> AllocatorSpec | None:
    """The spec that builds ``allocator``'s class (None for an allocator of its own)."""
    for found in _SPECS.values():
        if isinstance(found.build, type) and type(allocator) is found.build:
            return found
    return None


def style(name: str) -> Style | None:
    """The table and figure style of allocator ``name`` (None for a name that is not
    registered)."""
    try:
        return spec(name).style
    except ValueError:
        return None


def _parameters(base: str) -> dict[str, inspect.Parameter]:
    """The constructor parameters of a registered allocator."""
    build = _SPECS[base].build
    target = build.__init__ if isinstance(build, type) else build
    params = inspect.signature(target).parameters
    return {k: p for k, p in params.items() if k != "self"}


def check_name(name: str) -> tuple[str, dict[str, Any]]:
    """Parse an allocator name (plain or ``NAME[key=value,...]``) and check the registry name
    and the option names; returns ``(registry name, options)``. ValueError for an unknown
    allocator or a malformed name, TypeError for an option the constructor does not take
    (each naming it)."""
    base, options = parse_name(name)
    if base not in _SPECS:
        raise ValueError(f"unknown allocator {base!r}; known: {', '.join(_SPECS)}")
    params = _parameters(base)
    unknown = sorted(set(options) - set(params))
    if unknown:
        raise TypeError(f"{base} has no option {', '.join(map(repr, unknown))}; its "
                        f"options: {', '.join(params) or 'none'}")
    return base, options


def canonical_name(name: str) -> str:
    """One name per configuration: options sorted by key, those equal to the constructor's
    defaults (or to the spec's retire rule) dropped (``"spatial_queue[matrix=incomplete]"``
    -> ``"spatial_queue"``)."""
    base, options = check_name(name)
    params = _parameters(base)
    kept = {k: v for k, v in options.items()
            if k not in params or params[k].default is inspect.Parameter.empty
            or v != params[k].default}
    if "retire" in kept and kept["retire"] == _SPECS[base].retire:
        del kept["retire"]
    return format_name(base, kept)


def make_allocator(name: str, **kwargs: Any) -> Allocator:
    """A new allocator by registry name, plain or a variant ``NAME[key=value,...]``; the
    variant's options and ``kwargs`` go to its spec's ``build`` (an option in both is an
    error). ``learned`` imports torch only when its model is loaded."""
    base, options = check_name(name)
    both = sorted(set(options) & set(kwargs))
    if both:
        raise ValueError(f"option {', '.join(map(repr, both))} given both in the name "
                         f"{name!r} and as an argument")
    options.update(kwargs)
    return _SPECS[base].build(**options)


def as_distributed(allocator: Any) -> DistributedTeam:
    """The distributed form of ``allocator``: itself when it already is a team, else one
    protocol per robot built by its spec's robot factory (TypeError for an allocator whose
    spec declares none, or that no spec builds)."""
    if isinstance(allocator, DistributedTeam):
        return allocator
    found = spec_of(allocator)
    if found is None:
        raise TypeError(f"{type(allocator).__name__} is not a registered allocator: wrap its "
                        "robots' protocols in policies.DistributedTeam to run it with "
                        "coordination='distributed'")
    if found.robot is None:
        raise TypeError(f"{found.name} has no distributed protocol; it runs only with "
                        "coordination='ideal'")
    robot = found.robot

    def factory(index: int, team: TeamSpec, rng: np.random.Generator) -> Any:
        return robot(allocator, index, team, rng)

    return DistributedTeam(factory, name=found.name)


def reset_options(allocator: Any) -> dict[str, Any]:
    """The ``env.reset(options=...)`` that ``allocator``'s rules need (its
    ``reset_options()``, declared by :class:`policies.interface.HasRules`); empty for an
    allocator without rules of its own."""
    hook = getattr(allocator, "reset_options", None)
    return dict(hook()) if callable(hook) else {}


def allocator_stats(allocator: Any) -> dict[str, Any]:
    """``allocator.stats()`` (the episode's decision statistics, plain numbers), if it has
    that hook (:class:`policies.interface.HasRules`); empty otherwise."""
    hook = getattr(allocator, "stats", None)
    return dict(hook()) if callable(hook) else {}


def make_env(allocator: Any, render_mode: str | None = None, **config: Any) -> Any:
    """:func:`mrta_env.parallel_env` for ``allocator``: its rules (:func:`reset_options`, as
    config defaults) and, for the allocators of this package, which read only the action
    masks and the board view, ``observation="none"`` (no observation vectors to build) and
    ``invalid_action="raise"`` (a masked claim of theirs is a bug: an error, not the env's
    default penalty), unless ``config`` says otherwise. A key given in ``config`` wins;
    :func:`policies.rollout` carries out the allocator's rules however the env was built."""
    import mrta_env

    defaults: dict[str, Any] = dict(reset_options(allocator))
    if spec_of(allocator) is not None:
        defaults["observation"] = "none"
        defaults["invalid_action"] = "raise"
    merged: Mapping[str, Any] = {**defaults, **config}
    return mrta_env.parallel_env(render_mode=render_mode, **merged)
