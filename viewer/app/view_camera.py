"""The camera an image shows: one frozen object with the eye, target, up, field, clip planes
and the pixel size it is drawn at. GL-free.

Everything that shows, compares or measures the 3D view takes the same :class:`ViewCamera`:
the window's draw, the error view's GPU image and float64 reference, screenshots, picking,
light dragging, the light markers and the vector overlay. A ViewCamera refuses to be drawn
at another aspect than its own (:meth:`ViewCamera.projection_matrix`), so no part of the
viewer can draw one view while another measures a different one.

The framing rule (stated here once; docs/viewer.md quotes it): an image of W x H pixels
framed for a scene image of W_s x H_s keeps the scene camera's fov_y when W/H >= W_s/H_s;
a narrower image widens fov_y so the horizontal field stays the scene's,

    tan(fov_y'/2) = tan(fov_y/2) (W_s/H_s) / (W/H)     (at most MAX_FRAMED_FOV_Y).

The window frames its view for the scene's ``[render] size``. ``render --size WxH`` renders
the scene with ``[render] size = WxH``, so it frames for its own size and never widens; a
screenshot at a chosen size WxH is that image of the scene as it would be saved now
(:meth:`ViewCamera.for_image`), bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..scene import Camera

MAX_FRAMED_FOV_Y = 150.0  # degrees: framing a very narrow view widens the field this far at most


def framed_fov_y(fov_y: float, size, frame_size) -> float:
    """fov_y of an image of ``size`` framed for one of ``frame_size`` (the rule above)."""
    (w, h), (sw, sh) = size, frame_size
    if not (w and h and sw and sh) or w * sh >= sw * h:
        return float(fov_y)
    half = math.atan(math.tan(math.radians(fov_y) / 2.0) * (sw / sh) / (w / h))
    return min(math.degrees(2.0 * half), MAX_FRAMED_FOV_Y)


@dataclass(frozen=True)
class ViewCamera:
    """A scene camera drawn at ``size`` = (W, H) pixels: the fields of
    :class:`viewer.scene.Camera` (fov_y already framed) and the size; aspect = W / H.

    Both renderers take it wherever they take a Camera (view_matrix, projection_matrix, near,
    far); drawn at a size of another aspect it raises ValueError.
    """

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]
    fov_y: float
    near: float
    far: float
    size: tuple[int, int]

    @classmethod
    def framed(cls, camera: Camera, size, frame_size) -> ViewCamera:
        """``camera`` seen in an image of ``size`` framed for one of ``frame_size``."""
        size = (int(size[0]), int(size[1]))
        return cls(
            tuple(float(v) for v in camera.eye),
            tuple(float(v) for v in camera.target),
            tuple(float(v) for v in camera.up),
            framed_fov_y(camera.fov_y, size, frame_size),
            float(camera.near),
            float(camera.far),
            size,
        )

    @classmethod
    def for_image(cls, camera: Camera, size) -> ViewCamera:
        """What ``render --size WxH`` shows of a scene with ``camera``: framed for its own size."""
        return cls.framed(camera, size, size)

    def at(self, size) -> ViewCamera:
        """The same camera (field included) drawn at another pixel size, e.g. the error view's
        1/k image: the aspect follows the new size."""
        return replace(self, size=(int(size[0]), int(size[1])))

    @property
    def aspect(self) -> float:
        width, height = self.size
        return width / height if width and height else 1.0

    def scene_camera(self) -> Camera:
        """The plain :class:`viewer.scene.Camera` with these fields (the framed fov_y)."""
        return Camera(eye=self.eye, target=self.target, up=self.up, fov_y=self.fov_y, near=self.near, far=self.far)

    def view_matrix(self) -> np.ndarray:
        return self.scene_camera().view_matrix()

    def projection_matrix(self, aspect: float | None = None) -> np.ndarray:
        """The perspective of this camera at its own aspect; ``aspect`` (what a renderer computes
        from its target) must be that one: a target of another shape would show another view."""
        if aspect is not None and not math.isclose(aspect, self.aspect, rel_tol=1e-12):
            raise ValueError(
                f"a view camera for {self.size[0]}x{self.size[1]} (aspect {self.aspect:.6g}) "
                f"drawn at aspect {aspect:.6g}"
            )
        return self.scene_camera().projection_matrix(self.aspect)

    def view_projection(self) -> np.ndarray:
        return self.projection_matrix() @ self.view_matrix()
