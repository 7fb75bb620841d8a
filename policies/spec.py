"""What an allocator plug-in declares: :class:`AllocatorSpec`.

Each allocator is one package under :mod:`policies` whose ``__init__`` defines ``SPEC``, and
one line in :data:`policies.registry.PLUGINS`. The spec is everything the rest of mrta learns
of it: how to build its ideal (team-wide) allocator, how to build one robot's protocol for
``coordination="distributed"`` (or that it has none), the message kinds its robots send (with
their payload schemas, :class:`~mrta_env.MessageKind`), its retire rule, the variants the
evaluation runs beside it, and its label, abbreviation, colour and marker for tables and
figures. ``docs/adding-an-allocator.md`` walks through one.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrta_env import MessageKind
from mrta_env.sim.scenario import FEATURES

from .common.protocol import RobotProtocol
from .interface import Allocator, TeamSpec

__all__ = ["KINDS", "AllocatorSpec", "RobotFactory", "Style"]

# what kind of allocator a spec is (the registry's tables group by it)
KINDS = ("thesis", "reference", "planner", "sanity", "learned", "example")
RETIRE_RULES = ("when_useless", "at_end")
_COLOUR = re.compile(r"^#[0-9a-fA-F]{6}$")

# one robot's protocol in the distributed mode, from the configured ideal allocator (its
# options carry over), the robot's index, the team and the robot's own seeded generator
RobotFactory = Callable[[Any, int, TeamSpec, np.random.Generator], RobotProtocol]


@dataclass(frozen=True)
class Style:
    """How tables and figures show an allocator: ``label`` (a short abbreviation, e.g.
    ``"DG"``), ``description`` (a few words, for legends), ``color`` (``#rrggbb``; the
    shipped allocators use the Okabe-Ito colour-blind-safe palette) and a matplotlib
    ``marker``."""

    label: str
    description: str
    color: str
    marker: str

    def __post_init__(self) -> None:
        if not self.label:
            raise ValueError("a style needs a label")
        if not _COLOUR.match(self.color):
            raise ValueError(f"style {self.label}: color must be '#rrggbb', got "
                             f"{self.color!r}")


@dataclass(frozen=True)
class AllocatorSpec:
    """One allocator plug-in.

    ``name``: the registry name (an identifier; variants are ``name[key=value,...]``).
    ``kind``: one of :data:`KINDS`. ``summary``: one line for help texts. ``build``: the
    ideal allocator from its options (``build(**options)``, usually the class).
    ``robot``: one robot's protocol for the distributed mode (:data:`RobotFactory`), or
    None for an allocator that runs only with ``coordination="ideal"``. ``messages``: the
    message kinds its robots send besides the system ones (ACCEPT, PERFORMED, ...).
    ``retire``: its default retire rule (``"when_useless"`` or ``"at_end"``; None for one
    without the option). ``variants``: other readings that the thesis grid runs beside it
    (full names with options). ``style``: labels and colours. ``in_grid``: whether the
    evaluation's default grids include it. ``handles``: the scenario features beyond the
    thesis's world that it plans for (a subset of :data:`mrta_env.sim.scenario.FEATURES`:
    ``"priorities"``, ``"deadlines"``, ``"speeds"``, ``"sensors"``); :func:`policies.rollout`
    refuses it, by name, in a world that uses a feature it does not declare (the default,
    empty: only the thesis's world).
    """

    name: str
    kind: str
    summary: str
    build: Callable[..., Allocator]
    style: Style
    robot: RobotFactory | None = None
    messages: tuple[MessageKind, ...] = ()
    retire: str | None = "when_useless"
    variants: tuple[str, ...] = ()
    in_grid: bool = False
    handles: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"an allocator's name must be an identifier, got {self.name!r}")
        if self.kind not in KINDS:
            raise ValueError(f"allocator {self.name}: kind must be one of {KINDS}, got "
                             f"{self.kind!r}")
        if self.retire is not None and self.retire not in RETIRE_RULES:
            raise ValueError(f"allocator {self.name}: retire must be one of {RETIRE_RULES} "
                             f"or None, got {self.retire!r}")
        unknown = sorted(set(self.handles) - set(FEATURES))
        if unknown:
            raise ValueError(f"allocator {self.name}: handles names unknown scenario "
                             f"feature(s) {unknown}; known: {FEATURES}")
        for variant in self.variants:
            if not variant.startswith(self.name + "["):
                raise ValueError(f"allocator {self.name}: variant {variant!r} must read "
                                 f"{self.name}[key=value,...]")

    @property
    def distributed(self) -> bool:
        """Whether it has a protocol for ``coordination="distributed"``."""
        return self.robot is not None
