"""The viewer's mouse camera: a turntable orbit about the target (viewer/transforms.py), pan and zoom.

GL-free; it edits a :class:`viewer.scene.Camera`, the same one both renderers take, so
a screenshot, the reference and the window all see one view. Until the first move the
camera *is* the scene's (bit for bit), and :meth:`OrbitCamera.reset` returns to it.
"""

from __future__ import annotations

import math
import threading
import weakref
from dataclasses import replace

import numpy as np

from ..scene import Camera, Scene
from ..transforms import orbit

# A 200 px drag turns the view about 45 degrees at speed 1 (the View section's orbit speed).
ORBIT_RADIANS_PER_PIXEL = 0.004
ZOOM_PER_STEP = 0.9  # one wheel notch brings the eye 10% closer to the target
# The eye stays this far from the up axis: look_at(eye, target, up) needs up x (target - eye) != 0.
MIN_POLAR_ANGLE = math.radians(1.0)
FIT_MARGIN = 1.15  # fit leaves the bounding sphere 15% smaller than the view


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.sqrt(np.sum(v**2, axis=-1))  # the orbit's normalisation as first written (pyrr's), bit for bit


# The latest scene_bounds answers and what they were computed from: the light markers and
# labels ask every frame, and a pass over a big mesh's vertices costs seconds at 16 M faces.
# A few, not one: a background load computes the next scene's (viewer/app/document/loading.py) while
# the window asks for the current one's.
_known_bounds: list = []  # [(key, (centre, radius))], the newest last
KNOWN_BOUNDS = 4
_bounds_lock = threading.Lock()


def scene_bounds(scene: Scene) -> tuple[np.ndarray, float]:
    """World-space bounding sphere (centre, radius) of every object's transformed vertices:
    centred on their bounding box, radius = the farthest vertex from that centre. Remembered
    for the same meshes (by identity) under the same transforms. Safe from any thread."""
    key = tuple(
        (
            None if obj.geometry is None else weakref.ref(obj.geometry),  # not kept alive by this
            *(tuple(float(v) for v in values) for values in (obj.translate, obj.rotate, obj.scale)),
        )
        for obj in scene.objects
    )
    with _bounds_lock:
        known = next((value for k, value in _known_bounds if k == key), None)
    if known is None:
        known = _bounds(scene)
        with _bounds_lock:
            _known_bounds[:] = [(k, v) for k, v in _known_bounds if k != key][-(KNOWN_BOUNDS - 1) :] + [(key, known)]
    center, radius = known
    return center.copy(), radius


def _bounds(scene: Scene) -> tuple[np.ndarray, float]:
    points, boxes = [], []
    for obj in scene.objects:
        if obj.geometry is None:
            continue
        m = obj.model_matrix()
        if np.array_equal(m, np.eye(4)):  # the same numbers without the product's passes (p I + 0 = p exactly)
            points.append(obj.geometry.positions)
            boxes.append(obj.geometry.bounds)  # float64, cached on the mesh
            continue
        points.append(obj.geometry.positions @ m[:3, :3].T + m[:3, 3])
        boxes.append((points[-1].min(axis=0), points[-1].max(axis=0)))
    if not points:
        return np.zeros(3), 1.0
    low = np.min([lo for lo, _ in boxes], axis=0)
    high = np.max([hi for _, hi in boxes], axis=0)
    center = (low + high) / 2.0
    radius = max(float(np.sqrt(((p - center) ** 2).sum(axis=1).max())) for p in points)
    return center, max(radius, 1e-9)


class OrbitCamera:
    """Turntable camera: the eye orbits ``target`` about the scene camera's ``up`` axis.

    Pixel arguments are framebuffer pixels (the caller converts window coordinates).
    """

    def __init__(self, home: Camera):
        self.home = replace(home)
        self.current = replace(home)

    # -- state -------------------------------------------------------------------

    @property
    def camera(self) -> Camera:
        return self.current

    @property
    def distance(self) -> float:
        return float(np.linalg.norm(np.subtract(self.current.eye, self.current.target)))

    def _set(self, eye, target=None, **changes) -> None:
        target = self.current.target if target is None else target
        self.current = replace(
            self.current, eye=tuple(float(x) for x in eye), target=tuple(float(x) for x in target), **changes
        )

    def _basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, screen up, forward) unit vectors of the current view, in world space."""
        forward = _unit(np.subtract(self.current.target, self.current.eye))
        right = _unit(np.cross(forward, self.current.up))
        return right, np.cross(right, forward), forward

    # -- moves -------------------------------------------------------------------

    def orbit(self, dx: float, dy: float, speed: float = 1.0) -> None:
        """Drag by (dx, dy) pixels: yaw about ``up``, then pitch about the view's right axis.

        ``speed`` scales ORBIT_RADIANS_PER_PIXEL. Dragging right turns the scene right (the
        eye goes left); the polar angle between the eye offset and ``up`` stays within
        [MIN_POLAR_ANGLE, pi - MIN_POLAR_ANGLE].
        """
        step = ORBIT_RADIANS_PER_PIXEL * speed
        self.current = orbit(self.current, -dx * step, dy * step, MIN_POLAR_ANGLE)

    def pan(self, dx: float, dy: float, viewport_height: int, fov_y: float | None = None) -> None:
        """Move eye and target in the view plane so the target's depth follows the cursor:
        a pixel is 2 d tan(fov_y/2) / viewport_height world units at distance d (``fov_y``:
        the field the view shows, default the camera's own)."""
        right, screen_up, _ = self._basis()
        fov_y = self.current.fov_y if fov_y is None else fov_y
        per_pixel = 2.0 * self.distance * math.tan(math.radians(fov_y) / 2.0) / max(viewport_height, 1)
        shift = (-dx * right + dy * screen_up) * per_pixel
        self._set(np.add(self.current.eye, shift), np.add(self.current.target, shift))

    def zoom(self, steps: float) -> None:
        """Wheel ``steps`` notches (positive = closer): d <- d * ZOOM_PER_STEP^steps, within
        [1e-3, 1e3] times the home distance."""
        home = float(np.linalg.norm(np.subtract(self.home.eye, self.home.target)))
        steps = float(np.clip(steps, -1000.0, 1000.0))  # beyond the clamp anyway; no overflow
        distance = float(np.clip(self.distance * ZOOM_PER_STEP**steps, 1e-3 * home, 1e3 * home))
        direction = _unit(np.subtract(self.current.eye, self.current.target))
        self._set(np.add(self.current.target, direction * distance))

    def fit(self, center, radius: float, aspect: float) -> None:
        """Look at the sphere (center, radius) from the current direction, filling the
        narrower field of view: d = radius / sin(half angle) * FIT_MARGIN."""
        half_y = math.radians(self.current.fov_y) / 2.0
        half = min(half_y, math.atan(math.tan(half_y) * aspect))
        distance = radius / math.sin(half) * FIT_MARGIN
        direction = _unit(np.subtract(self.current.eye, self.current.target))
        eye = np.add(center, direction * distance)
        near, far = self.current.near, self.current.far
        if distance - radius < near * 2.0:
            near = max((distance - radius) / 2.0, distance * 1e-4)
        far = max(far, distance + 2.0 * radius)
        self._set(eye, center, near=float(near), far=float(far))

    def reset(self) -> None:
        self.current = replace(self.home)

    def rehome(self, home: Camera) -> None:
        """A new scene camera: make it home and go there."""
        self.home = replace(home)
        self.current = replace(home)
