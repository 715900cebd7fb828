"""Mouse drags on the 3D view: orbit (left), pan (right, middle, Shift+left), the split
divider; a click without motion picks a surface point (Ctrl+click, or any click while
the vector overlay is on). Works in window coordinates; the app supplies the layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .keymap import MOD_CONTROL, MOD_SHIFT, MOUSE_LEFT

CLICK_SLOP_PIXELS = 4  # a press and release closer than this is a click, not a drag
DIVIDER_GRAB_PIXELS = 6  # how near the split divider a press grabs it


@dataclass
class Drag:
    kind: str  # "orbit" | "pan" | "divider"
    button: int
    start: tuple[float, float]
    last: tuple[float, float]
    pick: bool = False  # a click (no motion past CLICK_SLOP_PIXELS) picks a surface point


def start_drag(button: int, mods: int, at, layout, options) -> Drag:
    """The drag a press of ``button`` at window point ``at`` begins."""
    left = button == MOUSE_LEFT and not (mods & MOD_SHIFT)
    kind = "orbit" if left else "pan"
    if left and options.split:
        px, _ = layout.to_view_pixels(*at)
        if abs(px - options.divider * layout.view_size[0]) <= DIVIDER_GRAB_PIXELS:
            kind = "divider"
    pick_on_click = kind == "orbit" and bool(mods & MOD_CONTROL or options.vectors)
    return Drag(kind, button, tuple(at), tuple(at), pick=pick_on_click)


def move_drag(drag: Drag, at, layout, orbit, options, view_fov_y: float | None = None) -> None:
    """Apply the motion from the drag's last point to ``at`` (``view_fov_y``: the field the
    view shows, so a pan keeps the target under the cursor)."""
    x, y = at
    if drag.pick:
        if math.hypot(x - drag.start[0], y - drag.start[1]) <= CLICK_SLOP_PIXELS:
            return  # still a click
        drag.pick = False
    px, py = layout.to_view_pixels(x, y)
    lx, ly = layout.to_view_pixels(*drag.last)
    dx, dy = px - lx, py - ly
    drag.last = (x, y)
    if drag.kind == "orbit":
        orbit.orbit(dx, dy, options.orbit_speed)
    elif drag.kind == "pan":
        orbit.pan(dx, dy, layout.view_size[1], view_fov_y)
    elif drag.kind == "divider":
        options.divider = float(np.clip(px / max(layout.view_size[0], 1), 0.0, 1.0))
