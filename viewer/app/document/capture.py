"""Screenshots: where they go and how they are written (PNG + float .npy, atomically)."""

from __future__ import annotations

import os
import time

import numpy as np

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
    """Mixed into :class:`~viewer.app.app.App`: the view as an image, and screenshots of it."""

    deferred_screenshot = None  # (stem, size) asked for while a placeholder showed

    def view_image(self) -> np.ndarray:
        """The current 3D view as rendered: (H, W, 4) float32 linear L_e, row 0 = top."""
        if self.view.target is None or self.view.target.size != self.view_size or self.drawn_simplified:
            self._render_view(exact=True)  # screenshots and the error view see the exact meshes
        return self.view.target.read()

    def image_camera(self, size: tuple[int, int]) -> ViewCamera:
        """The camera of a screenshot at a chosen ``size``: what ``render --size WxH`` shows of
        the scene saved now (the orbit's camera, framed for its own size: never widened)."""
        return ViewCamera.for_image(self.orbit.camera, size)

    def render_image(self, camera: ViewCamera) -> np.ndarray:
        """The current scene and options rendered off screen as ``camera`` shows them (at its
        size), with the window's renderer: (H, W, 4) float32, row 0 = top."""
        if camera == self.view_camera:
            return self.view_image()
        return self.view.render_image(self.scene, camera, self.options, self.message)

    def screenshot(self, stem: str | None = None, size: tuple[int, int] | None = None) -> tuple[str, str] | None:
        """Write the view as ``stem.png`` and ``stem.npy``, each atomically (absolute paths
        returned). ``size`` None: the panel's choice (window or chosen size). While the
        window shows a placeholder for a file still loading, the screenshot is taken once
        that file's scene is drawn (:meth:`take_deferred_screenshot`), and None returned."""
        if self.document.placeholder is not None:
            self.deferred_screenshot = (stem, size)
            self.message(f"screenshot: taken once {os.path.basename(self.document.placeholder)} has loaded")
            return None
        if size is None and not self.options.screenshot_at_window_size:
            size = tuple(self.options.screenshot_size)
        try:
            if size is None:  # the view as shown
                if not all(self.view_size):
                    raise OutputError("the window is minimised: nothing to take a screenshot of")
                image = self.view_image()
            else:  # `render --size WxH` of the scene saved now (viewer/app/view_camera.py)
                w, h = (int(s) for s in size)
                if not (1 <= w <= self.max_texture and 1 <= h <= self.max_texture):
                    raise OutputError(f"screenshot size {w}x{h}: each side must be 1 to {self.max_texture}")
                image = self.render_image(self.image_camera((w, h)))
            png, npy = write_screenshot(
                stem or next_screenshot_stem(self.options.screenshot_dir),
                image,
                self.options.exposure,
                self.options.tonemap,
            )
        except ViewerError as exc:
            self.message(str(exc), "error")
            return None
        self.last_screenshot = (png, npy)
        self.message(f"screenshot {png} ({image.shape[1]}x{image.shape[0]}) + .npy")
        return png, npy

    def take_deferred_screenshot(self) -> tuple[str, str] | None:
        """The screenshot asked for during a placeholder, once the file's scene is shown
        (called after each frame's drawing)."""
        if self.deferred_screenshot is None or self.document.placeholder is not None:
            return None
        (stem, size), self.deferred_screenshot = self.deferred_screenshot, None
        return self.screenshot(stem, size)

    def _drop_deferred_screenshot(self) -> None:
        """The file a screenshot waited for did not load: none is taken (of the placeholder)."""
        if self.deferred_screenshot is not None:
            self.deferred_screenshot = None
            self.message(f"screenshot not taken: {os.path.basename(self.document.placeholder or '')} did not load", "error")
