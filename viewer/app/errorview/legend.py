"""The error view's colour bar, drawn in the view: the heat map's log scale with a tick
and a label at every decade (viewer/app/errorview/comparison.py's HEAT_RANGE and colours).

:func:`legend_layout` is GL-free (rectangles and labels in window coordinates); the
panel draws them with imgui's draw list.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .comparison import HEAT_RANGE, heat_colors

BAR_WIDTH = 14  # window units
BAR_MARGIN = 12  # from the view's right, top and bottom edges
BAR_SLICES = 64  # colour steps along the bar
LABEL_WIDTH = 40  # room left of the bar for "1e-7"
TITLE = "error (log)"


@dataclass
class Legend:
    bar: tuple[float, float, float, float]  # x0, y0, x1, y1 (y0 on top)
    slices: list[tuple[float, float, tuple[int, int, int]]]  # (y top, y bottom, sRGB 0..255)
    ticks: list[tuple[float, str]]  # (y, label), high values on top
    title: tuple[float, float, str]  # (right edge, y, text)


def decade_label(exponent: int) -> str:
    return "1" if exponent == 0 else f"1e{exponent}"


def legend_layout(view: tuple[float, float, float, float], limits=HEAT_RANGE) -> Legend | None:
    """The colour bar at the right edge of ``view`` = (x, y, width, height) in window units;
    None if the view is too small to hold it. Position on the bar (0 bottom, 1 top) is
    (log10 e - log10 low) / (log10 high - log10 low), as the heat map colours it."""
    x, y, width, height = view
    if width < BAR_WIDTH + LABEL_WIDTH + 2 * BAR_MARGIN or height < 6 * BAR_MARGIN:
        return None
    x1 = x + width - BAR_MARGIN
    x0 = x1 - BAR_WIDTH
    top, bottom = y + 2 * BAR_MARGIN, y + height - BAR_MARGIN
    low, high = math.log10(limits[0]), math.log10(limits[1])

    def at(position: float) -> float:
        return bottom - position * (bottom - top)

    centres = (np.arange(BAR_SLICES) + 0.5) / BAR_SLICES
    colours = heat_colors(10.0 ** (low + centres * (high - low)), limits)[..., :3]
    slices = [
        (at((k + 1) / BAR_SLICES), at(k / BAR_SLICES), tuple(int(c) for c in colours[k])) for k in range(BAR_SLICES)
    ]
    ticks = [(at((e - low) / (high - low)), decade_label(e)) for e in range(math.ceil(low), math.floor(high) + 1)]
    return Legend((x0, top, x1, bottom), slices, ticks, (x1, y + BAR_MARGIN / 2, TITLE))


def draw_legend(imgui, draw_list, legend: Legend) -> None:
    """The bar, its ticks and labels, on ``draw_list`` (a dark backing keeps them legible)."""
    x0, y0, x1, y1 = legend.bar
    white = imgui.get_color_u32((1.0, 1.0, 1.0, 1.0))
    right, title_y, title = legend.title
    title_width = imgui.calc_text_size(title).x
    draw_list.add_rect_filled(
        (min(x0 - LABEL_WIDTH, right - title_width) - 4, title_y - 2),
        (x1 + 4, y1 + 6),
        imgui.get_color_u32((0.0, 0.0, 0.0, 0.55)),
    )
    for top, bottom, rgb in legend.slices:
        draw_list.add_rect_filled((x0, top), (x1, bottom), imgui.get_color_u32((*(c / 255.0 for c in rgb), 1.0)))
    draw_list.add_rect((x0, y0), (x1, y1), white)
    for y, label in legend.ticks:
        draw_list.add_line((x0 - 4, y), (x0, y), white)
        size = imgui.calc_text_size(label)
        draw_list.add_text((x0 - 6 - size.x, y - size.y / 2), white, label)
    draw_list.add_text((right - title_width, title_y), white, title)
