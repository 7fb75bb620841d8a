"""Allocator variants by name: ``NAME[key=value,...]``, for example
``"spatial_queue[matrix=own]"`` or ``"greedy[retire=when_useless]"``.

A variant name carries constructor options in the name itself, so that an evaluation grid can
run several readings of one allocator side by side and its rows, tables and figures tell them
apart. :func:`parse_name` splits a name into the registry name and its options (values are
read as ``true``/``false``, integers, floats, else strings); :func:`format_name` writes one
back (options sorted by key), and :func:`policies.registry.canonical_name` also drops the
options equal to the constructor's defaults, so that one configuration has one name: a plain
name is its own canonical form (old names keep working and keep their run keys).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

__all__ = ["format_name", "parse_name", "split_names", "variant_suffix"]

_NAME = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[([^\[\]]*)\])?$")
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _value(text: str) -> Any:
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_name(name: str) -> tuple[str, dict[str, Any]]:
    """``"spatial_queue[matrix=own]"`` -> ``("spatial_queue", {"matrix": "own"})``; a plain
    name has no options. ValueError naming the name when it is malformed (no closing
    bracket, an item without ``=``, a repeated key)."""
    text = name.strip()
    match = _NAME.match(text)
    if not match:
        raise ValueError(f"malformed allocator name {name!r}; expected NAME or "
                         "NAME[key=value,...], e.g. spatial_queue[matrix=own]")
    base, body = match.groups()
    options: dict[str, Any] = {}
    if body is None:
        return base, options
    for item in body.split(","):
        key, sep, value = (part.strip() for part in item.partition("="))
        if not sep or not _KEY.match(key) or not value:
            raise ValueError(f"malformed option {item.strip()!r} in allocator name {name!r}; "
                             "expected key=value")
        if key in options:
            raise ValueError(f"option {key!r} given twice in allocator name {name!r}")
        options[key] = _value(value)
    if not options:
        raise ValueError(f"empty option list in allocator name {name!r}")
    return base, options


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def format_name(base: str, options: Mapping[str, Any]) -> str:
    """``("greedy", {"retire": "when_useless"})`` -> ``"greedy[retire=when_useless]"``
    (options sorted by key; none: the plain name)."""
    if not options:
        return base
    return f"{base}[{','.join(f'{k}={_text(v)}' for k, v in sorted(options.items()))}]"


def variant_suffix(name: str) -> str:
    """The short tag of a variant for labels: its option values, ``"(own)"`` for
    ``spatial_queue[matrix=own]``, ``"(at_end,own)"`` for two options (by key); ``""`` for a
    plain or malformed name."""
    try:
        _, options = parse_name(name)
    except ValueError:
        return ""
    if not options:
        return ""
    return "(" + ",".join(_text(v) for _, v in sorted(options.items())) + ")"


def split_names(text: str) -> tuple[str, ...]:
    """Split a comma-separated list of allocator names, keeping commas inside brackets:
    ``"greedy,spatial_queue[matrix=own,retire=at_end]"`` -> two names."""
    names, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            names.append(text[start:i])
            start = i + 1
    names.append(text[start:])
    return tuple(n.strip() for n in names if n.strip())
