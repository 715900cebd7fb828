"""Screenshots: where they go and how they are written (PNG + float .npy, atomically)."""

from __future__ import annotations

import os
import time

from ...errors import OutputError, ViewerError
from ...io.images import write_npy, write_png
from ..view_camera import ViewCamera


def next_screenshot_stem(directory: str) -> str:
    """An absolute ``DIR/screenshot-STAMP-NNN`` that names no existing .png or .npy."""
    directory = os.path.abspath(os.path.expanduser(directory or "."))
    stamp = time.strftime("%Y%m%d-%H%M%S")
    for n in range(1000):
        stem = os.path.join(directory, f"screenshot-{stamp}-{n:03d}")
        if not os.path.exists(stem + ".png") and not os.path.exists(stem + ".npy"):
            return stem
    return os.path.join(directory, f"screenshot-{stamp}-{time.time_ns()}")


def write_screenshot(stem: str, image, exposure_stops: float = 0.0, tonemap: str = "clamp") -> tuple[str, str]:
    """``stem.png`` (sRGB of the tone-mapped L_e, as the window shows it) and ``stem.npy``
    (float32 as rendered); absolute paths."""
    png, npy = os.path.abspath(stem + ".png"), os.path.abspath(stem + ".npy")
    write_png(png, image, exposure_stops, tonemap)
    write_npy(npy, image)
    return png, npy


class Screenshots:
    """A part of :class:`~viewer.app.app.App` (``app.screenshots``): screenshots of the view,
    the last one written and one asked for while a placeholder showed. Given the document
    (its placeholder), the view options (where, what size, the tone map), the orbit camera (a
    chosen size frames its camera), ``message(text, level)``, the window's area (the view's
    size, the largest texture side) and the App's ``view_image()`` (the view as shown, exact)
    and ``render_image(camera)``."""

    def __init__(self, document, options, orbit, message, area, view_image, render_image):
        self.document, self.options, self.orbit, self._message, self.area = document, options, orbit, message, area
        self._view_image, self._render_image = view_image, render_image
        self.last: tuple[str, str] | None = None  # (png, npy) of the last screenshot
        self.deferred = None  # (stem, size) asked for while a placeholder showed

    def image_camera(self, size: tuple[int, int]) -> ViewCamera:
        """The camera of a screenshot at a chosen ``size``: what ``render --size WxH`` shows of
        the scene saved now (the orbit's camera, framed for its own size: never widened)."""
        return ViewCamera.for_image(self.orbit.camera, size)

    def take(self, stem: str | None = None, size: tuple[int, int] | None = None) -> tuple[str, str] | None:
        """Write the view as ``stem.png`` and ``stem.npy``, each atomically (absolute paths
        returned). ``size`` None: the panel's choice (window or chosen size). While the
        window shows a placeholder for a file still loading, the screenshot is taken once
        that file's scene is drawn (:meth:`take_deferred`), and None returned."""
        placeholder, options = self.document.placeholder, self.options
        if placeholder is not None:
            self.deferred = (stem, size)
            self._message(f"screenshot: taken once {os.path.basename(placeholder)} has loaded")
            return None
        if size is None and not options.screenshot_at_window_size:
            size = tuple(options.screenshot_size)
        try:
            if size is None:  # the view as shown
                if not all(self.area.view_size):
                    raise OutputError("the window is minimised: nothing to take a screenshot of")
                image = self._view_image()
            else:  # `render --size WxH` of the scene saved now (viewer/app/view_camera.py)
                w, h = (int(s) for s in size)
                most = self.area.max_texture
                if not (1 <= w <= most and 1 <= h <= most):
                    raise OutputError(f"screenshot size {w}x{h}: each side must be 1 to {most}")
                image = self._render_image(self.image_camera((w, h)))
            png, npy = write_screenshot(
                stem or next_screenshot_stem(options.screenshot_dir), image, options.exposure, options.tonemap
            )
        except ViewerError as exc:
            self._message(str(exc), "error")
            return None
        self.last = (png, npy)
        self._message(f"screenshot {png} ({image.shape[1]}x{image.shape[0]}) + .npy")
        return png, npy

    def take_deferred(self) -> tuple[str, str] | None:
        """The screenshot asked for during a placeholder, once the file's scene is shown
        (called after each frame's drawing)."""
        if self.deferred is None or self.document.placeholder is not None:
            return None
        (stem, size), self.deferred = self.deferred, None
        return self.take(stem, size)

    def drop_deferred(self) -> None:
        """The file a screenshot waited for did not load: none is taken (of the placeholder)."""
        if self.deferred is not None:
            self.deferred = None
            name = os.path.basename(self.document.placeholder or "")
            self._message(f"screenshot not taken: {name} did not load", "error")
