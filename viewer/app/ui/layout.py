"""Where things sit in the window: the panel on the left (its width the user drags), the
status bar along the bottom, the 3D view in the rest. Plain arithmetic, no GL, no imgui.

Two coordinate systems meet here: window units (the cursor's, imgui's; origin top-left)
and framebuffer pixels (GL's; larger on a high-DPI screen, origin bottom-left).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PANEL_MIN_WIDTH = 270  # window units: narrower and the widgets' labels do not fit
PANEL_MAX_WIDTH = 520
PANEL_SHARE = 0.36  # the panel's width before the user drags it: this share of the window
VIEW_MIN_WIDTH = 160  # the panel never leaves the 3D view less than this
VIEW_MIN_HEIGHT = 120
STATUS_LINES = 3  # figures; the latest message or error; the last screenshot
LINE_HEIGHT = 17  # imgui's default font line with spacing, window units
STATUS_HEIGHT = STATUS_LINES * LINE_HEIGHT + 10


UI_MIN_SIZE = (PANEL_MIN_WIDTH + VIEW_MIN_WIDTH, STATUS_HEIGHT + VIEW_MIN_HEIGHT)


def ui_fits(window_size) -> bool:
    """Whether the panel and the status bar fit beside a usable 3D view (UI_MIN_SIZE); in a
    smaller window (below the 640x480 the window asks for, e.g. a test's) the view takes the
    whole window and says why (overlays.small_window_hint)."""
    ww, wh = window_size
    return ww >= UI_MIN_SIZE[0] and wh >= UI_MIN_SIZE[1]


def panel_width_for(window_width: float, share: float | None = None) -> float:
    """The panel's width in a window ``window_width`` units wide: ``share`` of it (the user's,
    once they dragged the panel's edge, else PANEL_SHARE), bounded (panel_width_within). So
    the panel follows the window both ways: a window made narrower gives the view its room
    back, and a dragged width is kept as the same share."""
    return panel_width_within((PANEL_SHARE if share is None else share) * window_width, window_width)


def default_panel_width(window_width: float) -> float:
    """The panel's width until the user drags its edge: a share of the window, bounded."""
    return panel_width_for(window_width)


def panel_width_within(width: float, window_width: float) -> float:
    """``width`` bounded so the panel's labels fit and the 3D view keeps VIEW_MIN_WIDTH, in
    whole window units (imgui keeps a window's width whole: a fraction would read as a drag)."""
    upper = max(PANEL_MIN_WIDTH, min(PANEL_MAX_WIDTH, window_width - VIEW_MIN_WIDTH))
    return float(np.clip(round(width), PANEL_MIN_WIDTH, upper))


@dataclass(frozen=True)
class Layout:
    framebuffer: tuple[int, int]
    window: tuple[int, int]
    panel_width: float  # window units; 0 when the panel is hidden
    status_height: float  # window units; 0 when the status bar is hidden
    max_texture: int = 8192

    @property
    def scale(self) -> tuple[float, float]:
        """Framebuffer pixels per window unit (2 on a high-DPI screen at 200%)."""
        (fw, fh), (ww, wh) = self.framebuffer, self.window
        return (fw / ww if ww else 1.0, fh / wh if wh else 1.0)

    @property
    def view_rect(self) -> tuple[int, int, int, int]:
        """(x0, y0, width, height) of the 3D view in framebuffer pixels, y0 from the bottom;
        within the GL's texture size limit."""
        fw, fh = self.framebuffer
        sx, sy = self.scale
        x0 = min(fw, int(round(self.panel_width * sx)))
        y0 = min(fh, int(round(self.status_height * sy)))
        return (x0, y0, max(0, min(fw - x0, self.max_texture)), max(0, min(fh - y0, self.max_texture)))

    @property
    def view_size(self) -> tuple[int, int]:
        return self.view_rect[2:]

    @property
    def view_window_rect(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the 3D view in window units, origin top-left (overlays clip to it)."""
        x0, _, w, h = self.view_rect
        sx, sy = self.scale
        return (x0 / sx, 0.0, (x0 + w) / sx, h / sy)

    def to_view_pixels(self, x: float, y: float) -> tuple[float, float]:
        """Window coordinates (the cursor's) -> 3D view pixels, from the view's top-left corner."""
        sx, sy = self.scale
        return (x * sx - self.view_rect[0], y * sy)

    def to_window(self, px: float, py: float) -> tuple[float, float]:
        """3D view pixels (from its top-left corner) -> window coordinates."""
        sx, sy = self.scale
        return ((self.view_rect[0] + px) / sx, py / sy)


def project(camera, layout: Layout, world_point) -> tuple[float, float] | None:
    """Window coordinates of a world point (for labels), or None behind the eye."""
    from ..input.picking import view_pixel

    pixel = view_pixel(camera, layout.view_size, world_point)
    return layout.to_window(*pixel) if pixel is not None else None


class WindowArea:
    """A part of :class:`~viewer.app.app.App` (``app.area``): the window's size in window units
    and in framebuffer pixels, and where the panel, the status bar and the 3D view sit in it.
    Given the window (its first sizes), the view options (the panel shown, its share), the
    panel's opening (the view keeps to the side of a panel made or due), the frame clock (a
    resize asks for frames) and the GL's largest texture side."""

    def __init__(self, window, options, panels, clock, max_texture: int):
        self.options, self._panels, self._clock, self.max_texture = options, panels, clock, max_texture
        self.framebuffer_size = tuple(window.framebuffer_size())
        self.window_size = tuple(window.window_size())

    def on_framebuffer_size(self, width: int, height: int) -> None:
        self.framebuffer_size = (max(0, int(width)), max(0, int(height)))
        self._clock.wake()

    def on_window_size(self, width: int, height: int) -> None:
        self.window_size = (max(0, int(width)), max(0, int(height)))
        self._clock.wake()

    @property
    def ui_visible(self) -> bool:
        return self._panels.panel is not None and self.options.panel and ui_fits(self.window_size)

    @property
    def panel_width(self) -> float:
        """The panel's width in window units: a share of the window (the user's, once dragged)."""
        return panel_width_for(self.window_size[0], self.options.panel_share)

    @property
    def layout(self) -> Layout:
        shown = self._panels.expected and self.options.panel and ui_fits(self.window_size)
        return Layout(
            self.framebuffer_size,
            self.window_size,
            self.panel_width if shown else 0.0,
            STATUS_HEIGHT if shown else 0.0,
            self.max_texture,
        )

    @property
    def view_rect(self) -> tuple[int, int, int, int]:
        return self.layout.view_rect

    @property
    def view_size(self) -> tuple[int, int]:
        return self.layout.view_size

    def to_pixels(self, x: float, y: float) -> tuple[float, float]:
        """Window coordinates (the cursor's) -> 3D view pixels, from the view's top-left corner."""
        return self.layout.to_view_pixels(x, y)
