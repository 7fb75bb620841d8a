"""Pygame rendering of a :class:`~mrta_env.sim.views.RenderState`: an RGB array or a window.

The renderer only reads the snapshot it is given; it never touches the world. ``rgb_array``
mode draws on an off-screen ``pygame.Surface`` (no display needed) and returns an
``H x W x 3`` uint8 array; ``human`` mode shows the same picture in a window, paced at
``fps`` frames per second, and returns None.

The picture keeps the arena's aspect ratio: ``size`` (px) is the longer side of the arena
picture, the floor is scaled uniformly (px per metre) and framed by the walls. With ``hud``
on, a header band above the arena (:mod:`mrta_env.render.hud`) holds the status panel, a scale
bar in metres and the legend, so that nothing on the floor covers them; the picture is then
taller than the arena by the band's height. :meth:`Renderer.world_to_pixel` is the one world
(m, y north) to pixel (x right, y down) transform.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass

import numpy as np

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
import pygame  # noqa: E402
import pygame.gfxdraw  # noqa: E402

from ..config import EnvConfig  # noqa: E402
from ..sim.records import Status  # noqa: E402
from ..sim.views import RenderState  # noqa: E402
from . import palette  # noqa: E402
from .hud import Hud, Rows, status_template  # noqa: E402

RENDER_MODES = ("rgb_array", "human")
Colour = tuple[int, int, int]

FLOOR: Colour = (248, 246, 241)
GRID: Colour = (228, 224, 215)
GRID_MAJOR: Colour = (205, 200, 188)
WALL: Colour = (55, 58, 68)
OBSTACLE: Colour = (112, 114, 128)
TEXT: Colour = (35, 37, 45)
WHITE: Colour = palette.WHITE
# Every hue from the Okabe-Ito palette (mrta_env.render.palette), each used for one thing
# of a kind: robot bodies, task discs, heading marks. No orange: vermillion (a waiting task)
# is its near neighbour.
STATUS_COLOURS: dict[int, Colour] = {
    Status.FREE: palette.BLUISH_GREEN,
    Status.ASSIGNED: palette.BLUE,
    Status.INSPECTING: palette.REDDISH_PURPLE,
    Status.RETIRED: palette.PALE_GREY,
    Status.FAILED: palette.DARK_GREY,
}
STATUS_LABELS = {Status.FREE: "free", Status.ASSIGNED: "to task",
                 Status.INSPECTING: "inspecting", Status.RETIRED: "retired",
                 Status.FAILED: "failed"}
TASK_WAITING: Colour = palette.VERMILLION
TASK_HELD: Colour = palette.SKY_BLUE  # lighter than the blue of a robot on its way to it
TASK_DONE: Colour = palette.LIGHT_GREY
BEAM_CLEAR: Colour = (182, 192, 204)
BEAM_HIT: Colour = palette.BLACK
# Colour of a robot's heading mark by the controller layer that drove it (outlined in WALL,
# so that it shows on every body colour).
LAYER_COLOURS: dict[str, Colour] = {"stop": WHITE, "goal": WHITE, "bump": palette.BLACK,
                                    "avoid": palette.YELLOW, "predict": palette.SKY_BLUE}
LEGEND: Rows = [
    [("robot", None)] + [(STATUS_LABELS[s], c) for s, c in STATUS_COLOURS.items()],
    [("task", None), ("waiting", TASK_WAITING), ("held", TASK_HELD), ("done", TASK_DONE)],
    [("heading", None), ("avoid", LAYER_COLOURS["avoid"]), ("predict", LAYER_COLOURS["predict"]),
     ("bump", LAYER_COLOURS["bump"])],
    [("IR beam", None), ("clear", BEAM_CLEAR), ("hit", BEAM_HIT)],
]


def _tint(colour: Colour, amount: float) -> Colour:
    """``colour`` blended towards the floor colour by ``amount`` in [0, 1]."""
    return tuple(int(round(c + (f - c) * amount)) for c, f in zip(colour, FLOOR))  # type: ignore


@dataclass(frozen=True)
class Viewport:
    """Picture geometry: ``scale`` (px/m), wall ``margin`` (px), arena half extents (m), the
    picture's ``width`` and ``height`` (px) and the header band's height ``top`` (px) above
    the arena."""

    scale: float
    margin: int
    hx: float
    hy: float
    width: int
    height: int
    top: int = 0

    @classmethod
    def fit(cls, hx: float, hy: float, size: int, wall: float, top: int = 0) -> Viewport:
        """Fit a ``2hx x 2hy`` m arena with ``wall`` m walls so the longer side is ``size``,
        below a band of ``top`` px."""
        margin = max(4, int(round(size * wall / (2 * max(hx, hy)))))
        scale = (size - 2 * margin) / (2 * max(hx, hy))
        width = int(round(2 * hx * scale)) + 2 * margin
        height = int(round(2 * hy * scale)) + 2 * margin + top
        return cls(scale, margin, hx, hy, width, height, top)


def world_to_pixel(xy: np.ndarray, viewport: Viewport) -> np.ndarray:
    """World points ``(..., 2)`` (m, origin at the centre, y north) to pixels (x right, y
    down, origin at the top-left corner), as floats."""
    xy = np.asarray(xy, dtype=float)
    px = np.empty_like(xy)
    px[..., 0] = viewport.margin + (xy[..., 0] + viewport.hx) * viewport.scale
    px[..., 1] = viewport.top + viewport.margin + (viewport.hy - xy[..., 1]) * viewport.scale
    return px


class Renderer:
    """Draws render states of one arena (see the module docstring).

    ``cfg`` fixes the arena size; ``mode`` is ``"rgb_array"`` or ``"human"``; ``size`` is the
    longer side of the arena picture (px); ``fps`` paces the window in human mode; ``hud``
    toggles the header band (status panel, scale bar, legend); ``labels`` toggles robot ids.
    """

    def __init__(self, cfg: EnvConfig, mode: str = "rgb_array", size: int = 720,
                 fps: int = 10, hud: bool = True, labels: bool = True) -> None:
        if mode not in RENDER_MODES:
            raise ValueError(f"render mode must be one of {RENDER_MODES}, got {mode!r}")
        if size < 64:
            raise ValueError(f"size must be at least 64 px, got {size}")
        self.mode, self.fps, self.hud, self.labels = mode, fps, hud, labels
        hx, hy = cfg.arena.width / 2, cfg.arena.height / 2
        arena = Viewport.fit(hx, hy, size, cfg.arena.wall_thickness)
        ui = max(size, 240) / 720
        pygame.font.init()
        self._font = pygame.font.Font(None, max(10, round(21 * ui)))
        self._small = pygame.font.Font(None, max(9, round(16 * ui)))
        self._ui = ui
        self._hud = Hud(ui, arena.scale, arena.width,
                        status_template(cfg.num_robots, cfg.max_time), LEGEND) if hud else None
        self.viewport = Viewport.fit(hx, hy, size, cfg.arena.wall_thickness,
                                     self._hud.height if self._hud else 0)
        self._canvas = pygame.Surface((self.viewport.width, self.viewport.height))
        self._background: tuple[tuple, pygame.Surface] | None = None
        self._text_cache: dict[tuple, pygame.Surface] = {}
        self._window: pygame.Surface | None = None
        self._clock: pygame.time.Clock | None = None
        self._window_closed = False
        self.headless = False  # human mode without a display: SDL's dummy driver, no window

    @property
    def shape(self) -> tuple[int, int, int]:
        """Shape of the arrays :meth:`render` returns: (height, width, 3) px."""
        return self.viewport.height, self.viewport.width, 3

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """World points ``(..., 2)`` (m) to pixel coordinates ``(..., 2)`` of the picture."""
        return world_to_pixel(xy, self.viewport)

    # ----------------------------------------------------------------- public
    def render(self, state: RenderState) -> np.ndarray | None:
        """Draw ``state``; an ``(H, W, 3)`` uint8 array in rgb_array mode, None in human mode."""
        canvas = self._canvas
        canvas.blit(self._static(state.obstacles), (0, 0))
        if self._hud is not None:  # in its own band: the floor never covers it
            self._hud.draw_status(canvas.subsurface((0, 0, self.viewport.width,
                                                     self.viewport.top)), state)
        self._draw_tasks(canvas, state)
        self._draw_assignments(canvas, state)
        self._draw_beams(canvas, state)
        self._draw_robots(canvas, state)
        self._draw_task_labels(canvas, state)
        if self.mode == "human":
            self._show(canvas)
            return None
        data = pygame.image.tobytes(canvas, "RGB")
        return np.frombuffer(data, dtype=np.uint8).reshape(self.shape).copy()

    def close(self) -> None:
        """Close the window (human mode); safe to call more than once."""
        if self._window is not None:
            pygame.display.quit()
            self._window = None
            self._clock = None

    # ----------------------------------------------------------------- window
    def _show(self, canvas: pygame.Surface) -> None:
        if self._window_closed:
            return
        if self._window is None:
            self.headless = _ensure_video_driver()
            pygame.display.init()
            self._window = pygame.display.set_mode((self.viewport.width, self.viewport.height))
            pygame.display.set_caption("mrta")
            self._clock = pygame.time.Clock()
        for event in pygame.event.get():
            if event.type == pygame.QUIT:
                self._window_closed = True
                self.close()
                return
        self._window.blit(canvas, (0, 0))
        pygame.display.flip()
        self._clock.tick(self.fps)

    # ----------------------------------------------------------------- helpers
    def _px(self, value: float) -> int:
        """A UI length (px at size 720) at this picture's size."""
        return max(1, int(round(value * self._ui)))

    def _text(self, text: str, colour: Colour, small: bool = False) -> pygame.Surface:
        key = (text, colour, small)
        surf = self._text_cache.get(key)
        if surf is None:
            if len(self._text_cache) > 1024:
                self._text_cache.clear()
            surf = (self._small if small else self._font).render(text, True, colour)
            self._text_cache[key] = surf
        return surf

    def _blit_centred(self, canvas: pygame.Surface, surf: pygame.Surface,
                      centre: np.ndarray) -> None:
        rect = surf.get_rect(center=(int(round(centre[0])), int(round(centre[1]))))
        canvas.blit(surf, rect)

    # ----------------------------------------------------------------- static layer
    def _static(self, obstacles: tuple) -> pygame.Surface:
        """Band, floor, metre grid, walls, obstacles, drawn once per obstacle set."""
        if self._background is not None and self._background[0] == obstacles:
            return self._background[1]
        lay = self.viewport
        surf = pygame.Surface((lay.width, lay.height))
        surf.fill(WALL)
        floor = pygame.Rect(lay.margin, lay.top + lay.margin, lay.width - 2 * lay.margin,
                            lay.height - lay.top - 2 * lay.margin)
        surf.fill(FLOOR, floor)
        for axis, half in ((0, lay.hx), (1, lay.hy)):
            for k in range(-int(np.floor(half)), int(np.floor(half)) + 1):
                colour = GRID_MAJOR if k % 5 == 0 else GRID
                a = np.array([k, -lay.hy] if axis == 0 else [-lay.hx, k], dtype=float)
                b = np.array([k, lay.hy] if axis == 0 else [lay.hx, k], dtype=float)
                pa, pb = self.world_to_pixel(np.stack([a, b]))
                pygame.draw.line(surf, colour, pa, pb, 1)
        for poly in obstacles:
            pts = [tuple(p) for p in np.round(self.world_to_pixel(np.asarray(poly))).astype(int)]
            pygame.gfxdraw.filled_polygon(surf, pts, OBSTACLE)
            pygame.gfxdraw.aapolygon(surf, pts, WALL)
        if self._hud is not None:
            self._hud.draw_static(surf.subsurface((0, 0, lay.width, lay.top)))
        self._background = (obstacles, surf)
        return surf

    # ----------------------------------------------------------------- tasks
    @staticmethod
    def _task_colours(state: RenderState) -> list[Colour | None]:
        """Per task: waiting, held or done colour; None for tasks not (yet) on the board."""
        out: list[Colour | None] = []
        b = state.board
        for on_board, done, holder in zip(b.on_board.tolist(), b.complete.tolist(),
                                          b.assigned.tolist()):
            if done:
                out.append(TASK_DONE)
            elif not on_board:
                out.append(None)
            else:
                out.append(TASK_HELD if holder >= 0 else TASK_WAITING)
        return out

    def _task_radius_px(self, state: RenderState) -> int:
        return max(self._px(9), int(round(state.inspection_radius * self.viewport.scale)))

    def _draw_tasks(self, canvas: pygame.Surface, state: RenderState) -> None:
        """Tasks as discs of the inspection radius (at least big enough for their label)."""
        r = self._task_radius_px(state)
        centres = np.round(self.world_to_pixel(state.board.task_xy)).astype(int)
        for (x, y), colour in zip(centres.tolist(), self._task_colours(state)):
            if colour is None:
                continue
            fill = _tint(colour, 0.55 if colour != TASK_DONE else 0.5)
            pygame.gfxdraw.filled_circle(canvas, x, y, r, fill)
            pygame.gfxdraw.aacircle(canvas, x, y, r, colour)
            pygame.gfxdraw.aacircle(canvas, x, y, r - 1, colour)

    def _draw_task_labels(self, canvas: pygame.Surface, state: RenderState) -> None:
        """Remaining inspections of each open task, drawn over the robots to stay readable."""
        centres = self.world_to_pixel(state.board.task_xy)
        for c, colour, left, done in zip(centres, self._task_colours(state),
                                         state.board.remaining.tolist(),
                                         state.board.complete.tolist()):
            if colour is None or done:
                continue
            self._blit_centred(canvas, self._text(str(left), TEXT), c)

    def _draw_assignments(self, canvas: pygame.Surface, state: RenderState) -> None:
        """A line from each robot holding a task to that task."""
        holding = np.flatnonzero(state.board.task >= 0)
        if len(holding) == 0:
            return
        a = self.world_to_pixel(state.pos[holding])
        b = self.world_to_pixel(state.board.task_xy[state.board.task[holding]])
        for robot, pa, pb in zip(holding.tolist(), a, b):
            colour = _tint(STATUS_COLOURS[int(state.board.status[robot])], 0.45)
            pygame.draw.aaline(canvas, colour, pa, pb)

    # ----------------------------------------------------------------- robots
    def _draw_beams(self, canvas: pygame.Surface, state: RenderState) -> None:
        """IR beams of robots in play: faint when clear, bright up to the hit point."""
        alive = state.board.status <= Status.INSPECTING
        start = self.world_to_pixel(state.ir_start[alive])
        end = self.world_to_pixel(state.ir_end[alive])
        hit = state.ir_hit[alive]
        for s, e, h in zip(start.reshape(-1, 2), end.reshape(-1, 2), hit.reshape(-1).tolist()):
            if h:
                pygame.draw.line(canvas, BEAM_HIT, s, e, self._px(2))
            else:
                pygame.draw.aaline(canvas, BEAM_CLEAR, s, e)

    def _robot_outlines(self, state: RenderState) -> tuple[np.ndarray, np.ndarray]:
        """Body corners (m, 4, 2) and heading-mark triangles (m, 3, 2), in pixels."""
        half_l, half_w = state.robot_length / 2, state.robot_width / 2
        body = np.array([[half_l, half_w], [-half_l, half_w], [-half_l, -half_w],
                         [half_l, -half_w]])
        nose = np.array([[half_l * 0.95, 0.0], [-half_l * 0.1, half_w * 0.7],
                         [-half_l * 0.1, -half_w * 0.7]])
        c, s = np.cos(state.angle), np.sin(state.angle)
        rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (m, 2, 2)
        out = []
        for shape in (body, nose):
            world = state.pos[:, None, :] + np.einsum("mij,kj->mki", rot, shape)
            out.append(np.round(self.world_to_pixel(world)).astype(int))
        return out[0], out[1]

    def _draw_robots(self, canvas: pygame.Surface, state: RenderState) -> None:
        """Robots as oriented rectangles coloured by status, heading mark coloured by layer."""
        bodies, noses = self._robot_outlines(state)
        label_off = np.array([1.0, -1.0]) * (0.5 * state.robot_length * self.viewport.scale
                                             + self._px(7))
        centres = self.world_to_pixel(state.pos)
        for i, (body, nose) in enumerate(zip(bodies.tolist(), noses.tolist())):
            status = int(state.board.status[i])
            colour = STATUS_COLOURS.get(status, STATUS_COLOURS[Status.FREE])
            pygame.gfxdraw.filled_polygon(canvas, body, colour)
            pygame.gfxdraw.aapolygon(canvas, body, WALL)
            layer = (state.layer_names[int(state.layer[i])] if status <= Status.INSPECTING
                     else "stop")
            mark = LAYER_COLOURS.get(layer, WHITE)
            pygame.gfxdraw.filled_polygon(canvas, nose, mark)
            pygame.gfxdraw.aapolygon(canvas, nose, WALL)
            if self.labels:
                ink = tuple(int(c * 0.6) for c in colour)  # robot ids in their colour
                self._blit_centred(canvas, self._text(str(i), ink, small=True),
                                   centres[i] + label_off)


_DUMMY_BY_US = False  # this module switched SDL to its dummy video driver (no display)


def _ensure_video_driver() -> bool:
    """Use SDL's dummy video driver when no display is available (headless Linux); True
    when the window is the dummy driver's because of that (no window shows). Warns nothing:
    the env says so once an episode is rendered (``MRTAParallelEnv.step``), not when an env
    in human mode is only probed (Gymnasium's ``check_env`` makes, resets and renders one)."""
    global _DUMMY_BY_US
    if "SDL_VIDEODRIVER" in os.environ or not sys.platform.startswith("linux"):
        return _DUMMY_BY_US and os.environ.get("SDL_VIDEODRIVER") == "dummy"
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return False
    os.environ["SDL_VIDEODRIVER"] = "dummy"
    _DUMMY_BY_US = True
    return True
