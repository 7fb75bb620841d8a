"""How an allocator is named and drawn in tables and figures: the one lookup point.

- :func:`label`: its short label (the thesis's DG, RA, TM, H; a variant adds its options),
- :func:`legend_label`: ``"DG = decentralized greedy"``,
- :func:`style_of`: its colour (from the Okabe-Ito palette of :mod:`mrta_env.render.palette`,
  which the video renderer uses too) and marker,
- :func:`allocator_order`: the legend order.

Every table, figure and report section asks these functions, never the dictionaries below;
the labels, colours and markers are each allocator's own, declared in its plug-in's spec
(:class:`policies.spec.Style`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from mrta_env.render import palette
from policies import specs, style
from policies.variants import parse_name, variant_suffix

# the thesis's legend order (DG, RA, TM, H), then the online Hungarian
ORDER = ("greedy", "auction", "spatial_queue", "hungarian", "hungarian_online")
SPARE_MARKERS = ("v", "P", "h", "<", ">", "*", "p")


@dataclass(frozen=True)
class Style:
    """How a figure draws an allocator: ``color`` (``"#rrggbb"``), matplotlib ``marker``
    and legend ``label``."""

    color: str
    marker: str
    label: str

    def as_kwargs(self) -> dict[str, str]:
        """The style as matplotlib keyword arguments (``color``, ``marker``, ``label``)."""
        return {"color": self.color, "marker": self.marker, "label": self.label}


def base_name(name: str) -> str:
    """The registry name of an allocator or variant (``"spatial_queue[matrix=own]"`` ->
    ``"spatial_queue"``); a name it cannot read is its own base."""
    try:
        return parse_name(name)[0]
    except ValueError:
        return name


def label(name: str) -> str:
    """The thesis's label of an allocator (DG, RA, TM, H), or its own name; a variant adds
    its option values: ``TM(own)`` for ``spatial_queue[matrix=own]``, ``DG(when_useless)``
    for ``greedy[retire=when_useless]``."""
    base = base_name(name)
    own = style(base)
    short = own.label if own is not None else base
    return short if base == name else short + variant_suffix(name)


def legend_label(name: str) -> str:
    """``"DG = decentralized greedy"`` for a known allocator; the label alone for one
    without a description, e.g. ``"lookahead"``."""
    own = style(name) if base_name(name) == name else None
    short, long = label(name), (own.description if own is not None else None)
    return f"{short} = {long}" if long and long != short else short


def style_of(name: str, spare: int = 0, spares: Sequence[str] | None = None) -> Style:
    """The colour, marker and legend label of allocator ``name``; one without a style of its
    own gets spare style number ``spare`` from the hues ``spares`` (default
    :func:`spare_colours`; see :func:`styles_of`)."""
    own = style(name) if base_name(name) == name else None
    if own is not None:
        colour, marker = own.color, own.marker
    else:
        spares = spares or spare_colours()
        colour = spares[spare % len(spares)]
        marker = SPARE_MARKERS[spare % len(SPARE_MARKERS)]
    return Style(colour.lower(), marker, legend_label(name))


def colours() -> dict[str, str]:
    """Every registered allocator's own colour (``#rrggbb``)."""
    return {s.name: s.style.color for s in specs()}


def spare_colours(taken: Iterable[str] | None = None) -> tuple[str, ...]:
    """The palette's series hues that no registered allocator has (with ``taken``: none of
    those colours), for variants and allocators without a style of their own; when every
    hue is taken, all of them (the spare markers then keep the styles apart)."""
    used = {c.lower() for c in (colours().values() if taken is None else taken)}
    series = tuple(palette.hex_colour(h) for h in palette.SERIES)
    return tuple(c for c in series if c not in used) or series


def styles_of(allocators: Sequence[str]) -> dict[str, Style]:
    """:func:`style_of` of each allocator of one figure, the spare styles handed out in the
    given order, so that no two of them share a style while spares last. The spare hues are
    those that no allocator of this figure has as its own (the registry's ten allocators
    take all eight hues of the palette between them)."""
    own = [style(n) for n in allocators if base_name(n) == n and style(n) is not None]
    spares = spare_colours(s.color for s in own)
    used = {(s.color.lower(), s.marker) for s in own}
    spare, tries = 0, len(spares) * len(SPARE_MARKERS)
    out = {}
    for name in allocators:
        st = style_of(name, spare, spares)
        if not (base_name(name) == name and style(name) is not None):
            for _ in range(tries):  # the next spare style no line of this figure has
                if (st.color, st.marker) not in used:
                    break
                spare += 1
                st = style_of(name, spare, spares)
            used.add((st.color, st.marker))
            spare += 1
        out[name] = st
    return out


def allocator_order(names: Iterable[str]) -> list[str]:
    """Allocators in the thesis's legend order (DG, RA, TM, H), then the others by name;
    each variant right after its allocator."""
    def key(name: str) -> tuple[int, str, bool, str]:
        base = base_name(name)
        rank = ORDER.index(base) if base in ORDER else len(ORDER)
        return rank, base, name != base, name

    return sorted(set(names), key=key)
