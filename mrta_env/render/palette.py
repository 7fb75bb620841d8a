"""The one colour palette of the project: Okabe and Ito's eight colours, distinct for viewers
with any common colour-vision deficiency (M. Okabe, K. Ito, "Color Universal Design", 2008;
also B. Wong, Nature Methods 8:441, 2011), and the neutral greys beside them.

The video renderer (:mod:`mrta_env.render.renderer`) and the figures of :mod:`baselines`
take every hue from here. Orange and vermillion are the palette's closest pair: a picture
never uses both for two things of one kind (the renderer uses vermillion for waiting tasks and
no orange; the figures give orange to the fifth allocator only).

Pure data and two small helpers: importing it loads neither pygame nor matplotlib.
"""

from __future__ import annotations

Colour = tuple[int, int, int]  # 8-bit sRGB

BLACK: Colour = (0, 0, 0)
ORANGE: Colour = (230, 159, 0)  # E69F00
SKY_BLUE: Colour = (86, 180, 233)  # 56B4E9
BLUISH_GREEN: Colour = (0, 158, 115)  # 009E73
YELLOW: Colour = (240, 228, 66)  # F0E442
BLUE: Colour = (0, 114, 178)  # 0072B2
VERMILLION: Colour = (213, 94, 0)  # D55E00
REDDISH_PURPLE: Colour = (204, 121, 167)  # CC79A7
OKABE_ITO: dict[str, Colour] = {
    "black": BLACK, "orange": ORANGE, "sky blue": SKY_BLUE, "bluish green": BLUISH_GREEN,
    "yellow": YELLOW, "blue": BLUE, "vermillion": VERMILLION, "reddish purple": REDDISH_PURPLE,
}
WHITE: Colour = (255, 255, 255)
PALE_GREY: Colour = (200, 200, 200)  # retired robots: lighter than reddish purple
LIGHT_GREY: Colour = (180, 180, 180)
DARK_GREY: Colour = (70, 70, 70)
# Hues for series in a figure, in the order they are handed out (yellow last: it is the
# palette's faintest on white).
SERIES: tuple[Colour, ...] = (BLUE, VERMILLION, BLUISH_GREEN, REDDISH_PURPLE, ORANGE, SKY_BLUE,
                              BLACK, YELLOW)


def hex_colour(colour: Colour) -> str:
    """``"#0072b2"`` for ``(0, 114, 178)``: the form matplotlib takes."""
    if len(colour) != 3 or any(not (0 <= int(c) <= 255) for c in colour):
        raise ValueError(f"a colour is three 8-bit values, got {colour!r}")
    return "#" + "".join(f"{int(c):02x}" for c in colour)


def is_palette_colour(colour: Colour) -> bool:
    """True for one of the eight Okabe-Ito colours, white or one of the greys."""
    return tuple(colour) in {*OKABE_ITO.values(), WHITE, PALE_GREY, LIGHT_GREY, DARK_GREY}
