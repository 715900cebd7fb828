"""The camera as panel controls: eye, target, up, fov_y, near and far as numbers. GL-free.

They edit the view (:class:`~viewer.app.camera.OrbitCamera`'s current camera), the one
orbit and pan move too, so the numbers follow the mouse and the mouse starts from the
numbers. A value is checked by the rules of a scene file's [camera]
(:func:`viewer.io.scene_load.validate_camera`): a refused one leaves the view as it was.
"""

from __future__ import annotations

from dataclasses import replace

from ...errors import SceneError
from ...io.scene_load import validate_camera
from ..camera import OrbitCamera
from ..controls import Control

GROUP = "Camera"


def _camera_setter(orbit: OrbitCamera, name: str, convert):
    def set_value(value):
        candidate = replace(orbit.current)
        try:
            setattr(candidate, name, convert(value))  # the rules name the field edited (Camera.refusal_for)
            validate_camera(candidate)
        except SceneError as exc:
            raise ValueError(str(exc)) from None
        orbit.current = candidate

    return set_value


def _vector(value) -> tuple[float, float, float]:
    return tuple(float(x) for x in value)


def camera_controls(orbit: OrbitCamera) -> list[Control]:
    """The camera's controls (keys ``camera.eye`` ... ``camera.far``)."""
    current = lambda: orbit.current  # noqa: E731 - read at each call: orbit replaces its camera
    controls = [
        Control(
            f"camera.{name}",
            name,
            "vec3",
            (lambda name=name: getattr(current(), name)),
            _camera_setter(orbit, name, _vector),
            group=GROUP,
            speed=0.02,
        )
        for name in ("eye", "target", "up")
    ]
    controls += [
        Control(
            "camera.fov_y",
            "fov_y (degrees)",
            "float",
            lambda: current().fov_y,
            _camera_setter(orbit, "fov_y", float),
            group=GROUP,
            minimum=1.0,
            maximum=179.0,
            speed=0.2,
        ),
        Control(
            "camera.near",
            "near",
            "float",
            lambda: current().near,
            _camera_setter(orbit, "near", float),
            group=GROUP,
            minimum=0.0,
            speed=0.005,
        ),
        Control(
            "camera.far",
            "far",
            "float",
            lambda: current().far,
            _camera_setter(orbit, "far", float),
            group=GROUP,
            minimum=0.0,
            speed=0.5,
        ),
    ]
    return controls
