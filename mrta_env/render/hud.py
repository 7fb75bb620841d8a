"""The header band above the arena: the status panel (time, tasks, inspections, robots), a
scale bar in metres and the legend.

The band is its own strip of the picture, so nothing on the floor (a task near the top wall, a
robot) ever covers it and it never covers the floor. Its panels are laid out left to right
and wrap to a new row when the picture is too narrow.
"""

from __future__ import annotations

import numpy as np
import pygame

from ..sim.records import Status
from ..sim.views import RenderState

Colour = tuple[int, int, int]

BAND: Colour = (236, 233, 226)
PANEL: Colour = (255, 255, 255)
EDGE: Colour = (205, 200, 188)
TEXT: Colour = (35, 37, 45)
INK: Colour = (55, 58, 68)
Rows = list[list[tuple[str, "Colour | None"]]]



def status_template(robots: int, max_time: float) -> Rows:
    """The widest values the status panel must hold for a team of ``robots`` and episodes of
    at most ``max_time`` s, so that its size never changes."""
    r, t = "8" * len(str(robots)), "8" * len(str(int(max_time)))
    return [[("time", None), (f"{t}.8 s", None)],
            [("tasks done", None), ("888 / 888", None)],
            [("inspections", None), ("8888 / 8888", None)],
            [("robots", None), (f"{r} free, {r} busy, {r} out", None)]]


def nice_length(max_m: float) -> float:
    """The longest 1, 2 or 5 x 10^k metres not above ``max_m`` (at least 0.1 m)."""
    best = 0.1
    for k in range(-1, 4):
        for step in (1.0, 2.0, 5.0):
            if step * 10.0 ** k <= max_m:
                best = step * 10.0 ** k
    return best


class Hud:
    """Draws the band's panels at UI scale ``ui`` (1 at a 720 px picture) for a floor of
    ``scale`` px per metre and a picture ``width`` px wide; ``status`` is the status panel's
    template (:func:`status_template`), ``legend`` the legend's rows.

    One row when it fits: the status panel on the left, the legend on the right, the scale
    bar (the longest 1-2-5 length of at most a quarter of the width that fits) between them;
    else the three wrap into rows."""

    def __init__(self, ui: float, scale: float, width: int, status: Rows, legend: Rows
                 ) -> None:
        self.ui, self.scale, self.width = ui, scale, width
        self.font = pygame.font.Font(None, max(9, round(16 * ui)))
        self._cache: dict[tuple, pygame.Surface] = {}
        self.gap = self.px(10)
        self.legend = self._fitted(legend, width - 2 * self.gap)
        self.status_size = self.panel(status).get_size()
        room = width - self.status_size[0] - self.legend.get_width() - 4 * self.gap
        one_row = room - 2 * self.px(7) >= scale  # a bar of at least 1 m fits between
        limit = min(0.25 * width, room - 2 * self.px(7)) if one_row else 0.25 * width
        self.bar_m = nice_length(limit / scale)
        self.scale_bar = self._scale_bar()
        sizes = [self.status_size, self.scale_bar.get_size(), self.legend.get_size()]
        if one_row:
            mid = (self.gap + self.status_size[0] + width - self.gap - self.legend.get_width()
                   - self.scale_bar.get_width()) // 2
            self.places = [(self.gap, self.gap), (mid, self.gap),
                           (width - self.gap - self.legend.get_width(), self.gap)]
            self.height = max(h for _, h in sizes) + 2 * self.gap
        else:
            self.places, self.height = self._layout(sizes)

    def px(self, value: float) -> int:
        """A UI length (px at size 720) at this picture's size."""
        return max(1, int(round(value * self.ui)))

    def text(self, text: str, colour: Colour = TEXT) -> pygame.Surface:
        key = (text, colour)
        surf = self._cache.get(key)
        if surf is None:
            if len(self._cache) > 512:
                self._cache.clear()
            surf = self._cache[key] = self.font.render(text, True, colour)
        return surf

    def _layout(self, sizes: list[tuple[int, int]]) -> tuple[list[tuple[int, int]], int]:
        """Top-left corners of the panels, packed in rows, and the band's height (px)."""
        gap = self.gap
        places, x, y, row_h = [], gap, gap, 0
        for w, h in sizes:
            if x > gap and x + w + gap > self.width:
                x, y, row_h = gap, y + row_h + gap, 0
            places.append((x, y))
            x += w + gap
            row_h = max(row_h, h)
        return places, y + row_h + gap

    def _fitted(self, rows: Rows, max_width: int) -> pygame.Surface:
        """The panel of ``rows`` (each a heading cell and items), with the items of each row
        wrapped onto continuation rows until it is at most ``max_width`` px wide (or one item
        per row)."""
        longest = max(len(row) - 1 for row in rows)
        for per_row in range(longest, 0, -1):
            wrapped: Rows = []
            for head, *items in rows:
                for k in range(0, max(len(items), 1), per_row):
                    wrapped.append([head if k == 0 else ("", None), *items[k:k + per_row]])
            panel = self.panel(wrapped)
            if panel.get_width() <= max_width:
                break
        return panel

    def panel(self, rows: Rows, size: tuple[int, int] | None = None) -> pygame.Surface:
        """A panel: a grid of cells, each (text, swatch colour or None), columns aligned
        across rows; ``size`` fixes its size (px)."""
        pad, gap, sw, sgap = self.px(7), self.px(12), self.px(11), self.px(4)
        cells = [[(self.text(t), c) for t, c in row] for row in rows]
        row_h = max(s.get_height() for row in cells for s, _ in row) + self.px(4)
        n_cols = max(len(row) for row in cells)
        col_w = [max((row[k][0].get_width() + (sw + sgap if row[k][1] else 0)
                      for row in cells if k < len(row)), default=0) for k in range(n_cols)]
        if size is None:
            size = (sum(col_w) + gap * (n_cols - 1) + 2 * pad,
                    row_h * len(cells) + 2 * pad - self.px(4))
        panel = pygame.Surface(size)
        panel.fill(PANEL)
        pygame.draw.rect(panel, EDGE, panel.get_rect(), 1)
        for r, row in enumerate(cells):
            x, y = pad, pad + r * row_h
            for k, (surf, colour) in enumerate(row):
                cx = x
                if colour is not None:
                    top = y + (surf.get_height() - sw) // 2
                    pygame.draw.rect(panel, colour, (cx, top, sw, sw))
                    pygame.draw.rect(panel, INK, (cx, top, sw, sw), 1)
                    cx += sw + sgap
                panel.blit(surf, (cx, y))
                x += col_w[k] + gap
        return panel

    def _scale_bar(self) -> pygame.Surface:
        """A bar of :attr:`bar_m` metres at the floor's scale, with end ticks and a label."""
        pad, tick = self.px(7), self.px(5)
        length = int(round(self.bar_m * self.scale))
        label = self.text(f"{self.bar_m:g} m")
        w = length + 2 * pad
        h = max(self.status_size[1] // 2, label.get_height() + 2 * tick + 2 * pad)
        surf = pygame.Surface((max(w, label.get_width() + 2 * pad), h))
        surf.fill(PANEL)
        pygame.draw.rect(surf, EDGE, surf.get_rect(), 1)
        y = h - pad - tick
        x0 = (surf.get_width() - length) // 2
        pygame.draw.line(surf, INK, (x0, y), (x0 + length, y), self.px(2))
        for x in (x0, x0 + length):
            pygame.draw.line(surf, INK, (x, y - tick), (x, y + tick), 1)
        surf.blit(label, label.get_rect(midbottom=(surf.get_width() // 2, y - tick - 1)))
        return surf

    def draw_static(self, band: pygame.Surface) -> None:
        """The band's background, the scale bar and the legend."""
        band.fill(BAND)
        band.blit(self.scale_bar, self.places[1])
        band.blit(self.legend, self.places[2])

    def draw_status(self, band: pygame.Surface, state: RenderState) -> None:
        """Time, tasks done / arrived, inspections done / required, robots by status."""
        b = state.board
        arrived = b.on_board | b.complete
        need = int(b.required[arrived].sum())
        done = need - int(b.remaining[arrived].sum())
        counts = np.bincount(b.status.astype(int), minlength=len(Status))
        busy = int(counts[Status.ASSIGNED] + counts[Status.INSPECTING])
        out = int(counts[Status.RETIRED] + counts[Status.FAILED])  # retired or failed
        rows: Rows = [
            [("time", None), (f"{state.time:.1f} s", None)],
            [("tasks done", None), (f"{int(b.complete.sum())} / {int(arrived.sum())}", None)],
            [("inspections", None), (f"{done} / {need}", None)],
            [("robots", None), (f"{int(counts[Status.FREE])} free, {busy} busy, "
                                f"{out} out", None)],
        ]
        band.blit(self.panel(rows, self.status_size), self.places[0])
