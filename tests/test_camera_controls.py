"""The camera in the panel (viewer/app/ui/camera_controls.py), GL-free: the loader's rules,
and the numbers follow orbit and pan."""

from __future__ import annotations

import pytest

from viewer.app.camera import OrbitCamera
from viewer.app.ui.camera_controls import camera_controls
from viewer.scene import Camera


def controls(orbit):
    return {c.key: c for c in camera_controls(orbit)}


def test_every_camera_field_is_a_control_that_sets_the_view():
    orbit = OrbitCamera(Camera())
    c = controls(orbit)
    assert sorted(c) == sorted(f"camera.{n}" for n in ("eye", "target", "up", "fov_y", "near", "far"))
    c["camera.eye"].set((1.0, 2.0, 6.0))
    c["camera.fov_y"].set(55.0)
    c["camera.far"].set(250.0)
    assert orbit.current == Camera(eye=(1.0, 2.0, 6.0), fov_y=55.0, far=250.0)
    assert orbit.home == Camera()  # R still goes back to the scene's camera


@pytest.mark.parametrize(
    "key, value, field",
    [
        ("camera.far", 0.05, "camera.far"),  # not beyond near (0.1)
        ("camera.near", 0.0, "camera.near"),
        ("camera.fov_y", 179.5, "camera.fov_y"),
        ("camera.up", (0.0, 0.0, 0.0), "camera.up"),
        ("camera.up", (0.0, 0.0, -2.0), "camera.up"),  # parallel to the view direction
        ("camera.target", (0.0, 0.0, 4.0), "camera.target"),
        ("camera.eye", (float("nan"), 0.0, 4.0), "camera.eye"),
    ],
)
def test_a_value_the_loader_would_refuse_is_refused_in_one_line(key, value, field):
    orbit = OrbitCamera(Camera())
    with pytest.raises(ValueError) as caught:
        controls(orbit)[key].set(value)
    assert str(caught.value).startswith(field + ":") and "\n" not in str(caught.value)
    assert orbit.current == Camera()


def test_the_numbers_follow_orbit_and_pan():
    orbit = OrbitCamera(Camera())
    c = controls(orbit)
    orbit.orbit(40.0, -10.0)
    orbit.pan(5.0, 3.0, 240)
    assert c["camera.eye"].get() == orbit.current.eye and c["camera.target"].get() == orbit.current.target
    c["camera.target"].set((0.5, 0.0, 0.0))
    orbit.orbit(10.0, 0.0)  # the orbit starts from the typed target
    assert orbit.current.target == (0.5, 0.0, 0.0)
