"""Putting a frame on the window: the 3D view (as sRGB, or the error heat map) in its
rectangle, then the overlay lines scissored to it; the background colour elsewhere (the
panel and the status bar are drawn on top by imgui)."""

from __future__ import annotations

import numpy as np

from ...tonemap import display_pixels
from . import overlays


def srgb_display(linear) -> tuple[float, float, float]:
    """The 8-bit display value (0..1) of a linear colour, as the present pass shows it."""
    return tuple(float(c) / 255.0 for c in display_pixels(np.asarray(linear, dtype=np.float64)))


def present(ctx, layout, scene, camera, options, pick_report, texture, is_heat: bool, presenter, lines) -> None:
    """Draw ``texture`` (linear L_e, or 8-bit heat colours) into the view rectangle, and the
    markers, vectors and divider over it, none outside it."""
    ctx.screen.use()
    ctx.scissor = None
    x0, y0, width, height = layout.view_rect
    if (x0, y0) != (0, 0):
        ctx.viewport = (0, 0, *layout.framebuffer)
        ctx.screen.clear(*srgb_display(scene.render.background), 1.0)
    ctx.viewport = (x0, y0, width, height)
    presenter.draw(texture, mode=1 if is_heat else 0, exposure_stops=options.exposure, tonemap=options.tonemap)
    ctx.scissor = (x0, y0, width, height)  # no overlay line leaves the 3D view
    segments = overlays.world_segments(scene, options, pick_report)
    if len(segments):
        lines.draw(segments, camera.projection_matrix(width / height) @ camera.view_matrix())
    divider = overlays.divider_segment(options)
    if divider is not None:
        lines.draw(divider, np.eye(4))
    ctx.scissor = None
    ctx.viewport = (0, 0, *layout.framebuffer)
