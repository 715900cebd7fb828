"""The error view's colour bar (viewer/app/errorview/legend.py), GL-free."""

from __future__ import annotations

import numpy as np

from viewer.app.errorview.comparison import HEAT_RANGE, heat_colors
from viewer.app.errorview.legend import BAR_SLICES, legend_layout


def test_a_tick_at_every_decade_where_the_heat_map_puts_it():
    legend = legend_layout((400, 0, 600, 500))
    assert [label for _, label in legend.ticks] == ["1e-7", "1e-6", "1e-5", "1e-4", "1e-3", "1e-2", "1e-1", "1"]
    x0, top, x1, bottom = legend.bar
    assert 400 < x0 < x1 <= 1000 and 0 < top < bottom <= 500
    ys = [y for y, _ in legend.ticks]
    assert ys[0] == bottom and ys[-1] == top  # 1e-7 at the bottom, 1 on top
    np.testing.assert_allclose(np.diff(ys), (top - bottom) / 7)  # log scale: decades evenly spaced


def test_the_bar_shows_the_heat_maps_colours():
    legend = legend_layout((0, 0, 640, 480))
    assert len(legend.slices) == BAR_SLICES
    low, high = np.log10(HEAT_RANGE)
    _, top, _, bottom = legend.bar
    for y_top, y_bottom, rgb in legend.slices[::9]:
        position = (bottom - (y_top + y_bottom) / 2) / (bottom - top)
        expected = heat_colors(np.array([10.0 ** (low + position * (high - low))]))[0, :3]
        assert tuple(expected) == rgb
    assert legend.slices[0][2] == (0, 0, 0) or sum(legend.slices[0][2]) < 30  # low errors dark
    assert sum(legend.slices[-1][2]) > 700  # high errors near white


def test_no_legend_in_a_view_too_small_for_it():
    assert legend_layout((0, 0, 40, 300)) is None and legend_layout((0, 0, 300, 40)) is None
