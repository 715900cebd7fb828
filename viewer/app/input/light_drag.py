"""Moving lights in the view. GL-free float64.

Every light has a marker (viewer/app/gl/overlays.py): a point light's at its position, a
directional light's arrow handle outside the scene's bounding sphere, pointing the way
the light travels towards its centre. Pressing within :data:`GRAB_PIXELS` of a marker grabs it; dragging moves
the marker in the plane through it that faces the camera (the grab point stays under the
cursor). A point light goes where its marker goes. A directional light's handle moves on
the sphere about the centre it lives on (in the plane where the cursor is off that
sphere), and the light turns to shine from the handle towards the centre:
d = (center - handle) / |center - handle|.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...scene import Camera, Light
from ..gl.overlays import directional_anchor
from .picking import camera_ray, view_pixel

GRAB_PIXELS = 10.0  # how near a marker (framebuffer pixels) a press grabs it
PARALLEL_EPSILON = 1e-9  # a ray this close to parallel to the drag plane moves nothing


def marker_anchor(light: Light, center, radius: float) -> np.ndarray:
    """Where the light's marker is drawn (world space)."""
    if light.type == "point":
        return np.asarray(light.position, dtype=np.float64)
    return np.asarray(directional_anchor(light, np.asarray(center, dtype=np.float64), radius), dtype=np.float64)


def light_at(lights, camera: Camera, size, pixel, center, radius: float, grab: float = GRAB_PIXELS) -> int | None:
    """Index of the light whose marker is nearest ``pixel`` within ``grab`` pixels, or None."""
    best, best_distance = None, grab
    for index, light in enumerate(lights):
        xy = view_pixel(camera, size, marker_anchor(light, center, radius))
        if xy is None:
            continue
        distance = float(np.hypot(xy[0] - pixel[0], xy[1] - pixel[1]))
        if distance <= best_distance:
            best, best_distance = index, distance
    return best


@dataclass
class LightDrag:
    """One drag of light ``index``'s marker; the plane and the grab offset are fixed at the press."""

    index: int
    kind: str  # "point" | "directional"
    center: np.ndarray
    handle_radius: float  # a directional light's handle sphere
    plane_point: np.ndarray
    plane_normal: np.ndarray  # towards the eye
    offset: np.ndarray  # marker - grab point

    @classmethod
    def start(cls, index: int, light: Light, camera: Camera, size, pixel, center, radius: float) -> LightDrag:
        anchor = marker_anchor(light, center, radius)
        normal = np.subtract(camera.eye, camera.target)
        normal = normal / np.linalg.norm(normal)
        center = np.asarray(center, dtype=np.float64)
        drag = cls(index, light.type, center, float(np.linalg.norm(anchor - center)), anchor, normal, np.zeros(3))
        hit = drag._plane_hit(camera, size, pixel)
        if hit is not None:
            drag.offset = anchor - hit
        return drag

    def _plane_hit(self, camera: Camera, size, pixel) -> np.ndarray | None:
        origin, direction = camera_ray(camera, size, pixel)
        facing = float(direction @ self.plane_normal)
        if abs(facing) < PARALLEL_EPSILON:
            return None
        t = float((self.plane_point - origin) @ self.plane_normal) / facing
        return origin + t * direction if t > 0.0 else None

    def _sphere_hit(self, camera: Camera, size, pixel) -> np.ndarray | None:
        """The nearest point in front of the eye where the cursor's ray meets the handle's
        sphere: t = -b -+ sqrt(b^2 - c), b = u.(o - center), c = |o - center|^2 - r^2."""
        origin, direction = camera_ray(camera, size, pixel)
        to_origin = origin - self.center
        b = float(direction @ to_origin)
        c = float(to_origin @ to_origin) - self.handle_radius**2
        disc = b * b - c
        if disc < 0.0:
            return None
        for t in (-b - np.sqrt(disc), -b + np.sqrt(disc)):
            if t > 0.0:
                return origin + t * direction
        return None

    def move(self, camera: Camera, size, pixel) -> dict | None:
        """The light's new field for the cursor at ``pixel``: {"position": ...} or
        {"direction": ...}; None where the cursor's ray misses the drag plane."""
        if self.kind == "point":
            hit = self._plane_hit(camera, size, pixel)
            if hit is None:
                return None
            return {"position": tuple(float(x) for x in hit + self.offset)}
        anchor = self._sphere_hit(camera, size, pixel)
        if anchor is None:
            hit = self._plane_hit(camera, size, pixel)
            if hit is None:
                return None
            anchor = hit + self.offset
        towards = self.center - anchor
        length = float(np.linalg.norm(towards))
        if length < 1e-12 * max(1.0, float(np.linalg.norm(self.center))):
            return None  # the handle on the centre: no direction
        return {"direction": tuple(float(x) for x in towards / length)}
