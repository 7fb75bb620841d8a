"""The env's reference tables, printed from the declarations in the code: actions
(:data:`mrta_env.api.spaces.ACTION_SPACES`), the flat observation
(:data:`mrta_env.api.observations.OWN_ELEMENTS`, ``TASK_ELEMENTS``, ``MATE_ELEMENTS``), the
features (:data:`mrta_env.api.features.FEATURE_OWN_ELEMENTS`, ...), the reward terms
(:data:`mrta_env.api.rewards.TERM_COUNTS` with the weights of
:class:`~mrta_env.config.RewardConfig`) and the config keys of a config section (its
dataclass fields and defaults).

Each function returns a Markdown table. The env's docstring (``help(MRTAParallelEnv)``) and
the documentation site (``docs/hooks.py``) print these, so that each table is written once,
in the code that it describes.
"""

from __future__ import annotations

import dataclasses
import re
import typing
from collections.abc import Iterable, Sequence
from typing import Any

from ..config import EnvConfig, FeatureConfig, RewardConfig
from .features import FEATURE_MATE_ELEMENTS, FEATURE_OWN_ELEMENTS, FEATURE_TASK_ELEMENTS
from .observations import MATE_ELEMENTS, OWN_ELEMENTS, TASK_ELEMENTS, own_feature_names
from .rewards import TERM_COUNTS
from .spaces import ACTION_SPACES

__all__ = ["action_table", "config_table", "feature_table", "markdown_table",
           "observation_table", "reward_table"]


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown table (``|`` in cells escaped outside code spans; Python-Markdown, which
    renders the docs, keeps a code span's pipes in its cell)."""
    def cell(value: Any) -> str:  # a pipe inside a code span is left as it is
        parts = re.split(r"(``.*?``|`[^`]*`)", str(value))
        return "".join(p if p.startswith("`") else p.replace("|", "\\|") for p in parts)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def action_table() -> str:
    """The action spaces of each action mode."""
    return markdown_table(("config", "space per agent", "meaning"), ACTION_SPACES)


def observation_table(n_ir: int = 4) -> str:
    """The flat observation's elements (``observation="full"``; ``"own"`` keeps the own
    block) with ``n_ir`` IR sensors: index, name, meaning, unit. Task slot ``j`` starts at
    ``own + 9 j``, teammate slot ``k`` (teammates in index order, skipping oneself) at
    ``own + 9 max_tasks + 4 k``."""
    rows: list[tuple[str, str, str, str]] = []
    i = 0
    for name, meaning, unit in OWN_ELEMENTS:
        if "{i}" in name:
            rows.append((f"{i} .. {i + n_ir - 1}", f"``ir_0`` .. ``ir_{n_ir - 1}``", meaning,
                         unit))
            i += n_ir
        else:
            rows.append((str(i), f"``{name}``", meaning, unit))
            i += 1
    own = len(own_feature_names(n_ir))
    assert i == own
    for j, (name, meaning, unit) in enumerate(TASK_ELEMENTS):
        rows.append((f"{own} + 9 j + {j}", f"task slot j: ``{name}``", meaning, unit))
    for j, (name, meaning, unit) in enumerate(MATE_ELEMENTS):
        rows.append((f"{own} + 9 n + 4 k + {j}", f"teammate slot k: ``{name}``", meaning,
                     unit))
    return markdown_table(("index", "element", "meaning", "unit"), rows)


def feature_table(config: FeatureConfig | None = None) -> str:
    """The count-independent features (``observation="features"``): index, block, name,
    meaning, scale, for ``config`` (default ``k_tasks=6``, ``k_mates=3``: 82 numbers)."""
    cfg = config or FeatureConfig()
    own, task = len(FEATURE_OWN_ELEMENTS), len(FEATURE_TASK_ELEMENTS)
    rows: list[tuple[str, str, str, str]] = []
    for i, (name, meaning, scale) in enumerate(FEATURE_OWN_ELEMENTS):
        rows.append((str(i), f"own: ``{name}``", meaning, scale))
    for j, (name, meaning, scale) in enumerate(FEATURE_TASK_ELEMENTS):
        rows.append((f"{own} + {task} s + {j}", f"task slot s < {cfg.k_tasks}: ``{name}``",
                     meaning, scale))
    mate0 = own + task * cfg.k_tasks
    for j, (name, meaning, scale) in enumerate(FEATURE_MATE_ELEMENTS):
        rows.append((f"{mate0} + {len(FEATURE_MATE_ELEMENTS)} k + {j}",
                     f"teammate slot k < {cfg.k_mates}: ``{name}``", meaning, scale))
    return markdown_table(("index", "element", "meaning", "scale"), rows)


def reward_table(weights: RewardConfig | None = None) -> str:
    """The reward terms, what each counts in a step and its weight (default weights:
    :class:`RewardConfig`)."""
    w = weights or RewardConfig()
    return markdown_table(("term (``rewards`` key)", "counts", "weight"),
                          ((f"``{t}``", what, f"{getattr(w, t):+g}")
                           for t, what in TERM_COUNTS.items()))


def _type_name(hint: Any) -> str:
    """``int``, ``str | None``, ``tuple[TaskSpec, ...]``: the hint without module paths."""
    text = hint.__name__ if isinstance(hint, type) else str(hint)
    return re.sub(r"\b(?:[a-z_]\w*\.)+(?=[A-Za-z_])", "", text)


def config_table(section: type = EnvConfig) -> str:
    """The keys of a config section (a dataclass of :mod:`mrta_env.config`): key, type,
    default; a nested section shows its class."""
    hints = typing.get_type_hints(section)
    rows = []
    for f in dataclasses.fields(section):
        if f.default is not dataclasses.MISSING:
            default = f"``{f.default!r}``"
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            made = f.default_factory()  # type: ignore[misc]
            default = (f"{type(made).__name__}()" if dataclasses.is_dataclass(made)
                       else f"``{made!r}``")
        else:
            default = "(required)"
        rows.append((f"``{f.name}``", f"``{_type_name(hints[f.name])}``", default))
    return markdown_table(("key", "type", "default"), rows)
