"""Dragging lights in the view (viewer/app/input/light_drag.py), GL-free: the maths against the
pixel convention of viewer/app/input/picking.py."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.app.input.light_drag import LightDrag, light_at, marker_anchor
from viewer.app.input.picking import camera_ray
from viewer.app.input.picking import view_pixel as project
from viewer.scene import Camera, Light

SIZE = (320, 240)
CAMERA = Camera(eye=(0.5, 1.0, 5.0), target=(0.0, 0.2, 0.0))
CENTER, RADIUS = np.array([0.0, 0.0, 0.0]), 1.0


def test_project_inverts_camera_ray():
    for pixel in ((10.5, 20.5), (160.0, 120.0), (300.25, 5.75)):
        origin, direction = camera_ray(CAMERA, SIZE, pixel)
        np.testing.assert_allclose(project(CAMERA, SIZE, origin + 3.7 * direction), pixel, atol=1e-9)
    assert project(CAMERA, SIZE, np.array([0.5, 1.0, 9.0])) is None  # behind the eye


def test_a_press_grabs_the_nearest_marker_within_reach():
    lights = [Light("point", position=(1.0, 1.0, 1.0)), Light("directional", direction=(0.0, -1.0, 0.0))]
    for index, light in enumerate(lights):
        x, y = project(CAMERA, SIZE, marker_anchor(light, CENTER, RADIUS))
        assert light_at(lights, CAMERA, SIZE, (x + 3.0, y - 4.0), CENTER, RADIUS) == index
    x, y = project(CAMERA, SIZE, marker_anchor(lights[0], CENTER, RADIUS))
    assert light_at(lights, CAMERA, SIZE, (x + 12.0, y), CENTER, RADIUS) is None


def test_a_point_light_follows_the_cursor_in_the_plane_facing_the_camera():
    light = Light("point", position=(1.0, 1.0, 1.0))
    x, y = project(CAMERA, SIZE, marker_anchor(light, CENTER, RADIUS))
    drag = LightDrag.start(0, light, CAMERA, SIZE, (x + 2.0, y + 1.0), CENTER, RADIUS)  # grabbed a bit off
    moved = drag.move(CAMERA, SIZE, (x + 42.0, y - 29.0))["position"]
    np.testing.assert_allclose(project(CAMERA, SIZE, moved), (x + 40.0, y - 30.0), atol=1e-7)
    forward = np.subtract(CAMERA.target, CAMERA.eye)
    # the same depth along the view direction: the plane faces the camera
    assert abs(np.dot(np.subtract(moved, light.position), forward)) < 1e-9
    assert drag.move(CAMERA, SIZE, (x + 2.0, y + 1.0))["position"] == pytest.approx(light.position, abs=1e-9)


def test_a_directional_handle_stays_under_the_cursor_and_turns_the_light():
    light = Light("directional", direction=(0.0, -1.0, -0.2))
    x, y = project(CAMERA, SIZE, marker_anchor(light, CENTER, RADIUS))
    drag = LightDrag.start(0, light, CAMERA, SIZE, (x, y), CENTER, RADIUS)
    direction = np.array(drag.move(CAMERA, SIZE, (x - 25.0, y + 10.0))["direction"])
    assert abs(np.linalg.norm(direction) - 1.0) < 1e-12
    handle = marker_anchor(Light("directional", direction=tuple(direction)), CENTER, RADIUS)
    np.testing.assert_allclose(project(CAMERA, SIZE, handle), (x - 25.0, y + 10.0), atol=1e-7)
    # off the handle's sphere: it still turns, through the drag plane
    far = drag.move(CAMERA, SIZE, (5.0, 5.0))["direction"]
    assert np.isfinite(far).all() and abs(np.linalg.norm(far) - 1.0) < 1e-12
