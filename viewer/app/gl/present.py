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


class Screen:
    """A part of :class:`~viewer.app.app.App` (``app.screen``): the GL pieces that put a frame on
    the window (the present pass, the overlay lines), the labels drawn over the view, and the
    last GL error said (each said once). Given the GL context, the window's area, the view
    options, the view drawer (its target), the picking (the vectors drawn), the loader (a
    placeholder's labels), the panel's opening (a hint when the panel does not fit) and
    ``message(text, level)``."""

    def __init__(self, ctx, area, options, view, picking, loader, panels, message):
        from .pieces import LineOverlay, Presenter

        self.ctx, self.area, self.options, self.view, self.picking = ctx, area, options, view, picking
        self._loader, self._panels, self._message = loader, panels, message
        self.presenter, self.lines = Presenter(ctx), LineOverlay(ctx)
        self._last_gl_error = None

    def present(self, scene, camera, heat) -> None:
        """The view (or ``heat``, the error view's texture, if not None) and its overlays."""
        texture = heat if heat is not None else self.view.target.color
        layout, report, pieces = self.area.layout, self.picking.report, (self.presenter, self.lines)
        present(self.ctx, layout, scene, camera, self.options, report, texture, heat is not None, *pieces)

    def labels(self, scene, camera) -> list[tuple[float, float, tuple, str]]:
        """(x, y, rgba, text) in window coordinates for the panel to draw over the 3D view."""
        layout, options = self.area.layout, self.options
        panel_hidden = self._panels.panel and options.panel and not self.area.ui_visible
        hint = overlays.small_window_hint(layout) if panel_hidden else []
        shown = self._loader.placeholder_labels(layout) or overlays.labels(
            scene, camera, layout, options, self.picking.report
        )
        return shown + hint

    def check_gl_errors(self) -> None:
        for _ in range(8):
            error = self.ctx.error
            if error == "GL_NO_ERROR":
                return
            if error != self._last_gl_error:
                self._message(f"OpenGL reported {error}", "error")
                self._last_gl_error = error

    def release(self) -> None:
        self.lines.release()
        self.presenter.release()
