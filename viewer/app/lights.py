"""The lights as the viewer edits them: each light's controls, where a new light goes (so it
visibly lights the scene and its marker shows), adding and removing one. A setter applies a
valid value or raises ``ValueError`` naming the control (viewer/app/controls.py's checks).
"""

from __future__ import annotations

import math

import numpy as np

from .. import rules
from ..scene import ATTENUATION_MODELS, LIGHT_TYPES, MAX_LIGHTS, Attenuation, Light, Scene
from .controls import Control, clamped, coefficients, ruled, setter


def light_controls(j: int, light: Light) -> list[Control]:
    group = f"Light {j}"
    att = light.attenuation

    def set_model(value):
        model = ruled(rules.choice, "attenuation", ATTENUATION_MODELS)(value)
        coefficients(att.coefficients, model, "attenuation")
        att.model = model

    controls = [
        Control(
            f"lights[{j}].enabled", "on", "bool", lambda: light.enabled, setter(light, "enabled", bool), group=group
        ),
        Control(
            f"lights[{j}].type",
            "type",
            "choice",
            lambda: light.type,
            setter(light, "type", ruled(rules.choice, "light type", LIGHT_TYPES)),
            group=group,
            options=LIGHT_TYPES,
            option_labels=LIGHT_TYPES,
        ),
        Control(
            f"lights[{j}].color",
            "colour",
            "color",
            lambda: light.color,
            setter(light, "color", ruled(rules.color, "light colour")),
            group=group,
        ),
        Control(
            f"lights[{j}].intensity",
            "intensity",
            "float",
            lambda: light.intensity,
            setter(light, "intensity", clamped(rules.intensity, "intensity", 0.0)),
            group=group,
            minimum=0.0,
            maximum=0.0,
            speed=0.01,
        ),
        Control(
            f"lights[{j}].position",
            "position",
            "vec3",
            lambda: light.position,
            setter(light, "position", ruled(rules.vector, "light position")),
            group=group,
            speed=0.02,
        ),
        Control(
            f"lights[{j}].direction",
            "direction",
            "vec3",
            lambda: light.direction,
            setter(light, "direction", ruled(rules.direction, "light direction")),
            group=group,
            speed=0.01,
        ),
        Control(
            f"lights[{j}].attenuation",
            "attenuation",
            "choice",
            lambda: att.model,
            set_model,
            group=group,
            options=ATTENUATION_MODELS,
            option_labels=ATTENUATION_MODELS,
        ),
        Control(
            f"lights[{j}].coefficients",
            "F0 F1 F2",
            "vec3",
            lambda: att.coefficients,
            setter(att, "coefficients", lambda v: coefficients(v, att.model, "attenuation")),
            group=group,
            minimum=0.0,
            speed=0.005,
        ),
    ]
    return controls


def new_light_position(center, radius: float, camera=None) -> tuple[float, float, float]:
    """Where a new light goes: half way from the scene's centre to the eye, a little up and
    right in the view (inside the frustum, so its marker shows), on the seen side of the
    objects (so it lights what the user looks at). Without a camera: above and in front."""
    center = np.asarray(center, dtype=float)
    if camera is None:
        return tuple(float(c) for c in center + radius * np.array([2.0, 2.5, 2.5]))
    eye, up = np.asarray(camera.eye, dtype=float), np.asarray(camera.up, dtype=float)
    to_eye = eye - center
    distance = float(np.linalg.norm(to_eye))
    if distance <= 1e-9:
        return tuple(float(c) for c in center + radius * np.array([2.0, 2.5, 2.5]))
    forward = -to_eye / distance
    right = np.cross(forward, up)
    right = right / (np.linalg.norm(right) or 1.0)
    screen_up = np.cross(right, forward)
    along = 0.5 * distance  # from the eye
    half_height = along * math.tan(math.radians(camera.fov_y) / 2.0)
    p = eye + forward * along + (0.45 * right + 0.55 * screen_up) * half_height
    return tuple(float(c) for c in p)


def add_light(scene: Scene, kind: str = "point", center=(0.0, 0.0, 0.0), radius: float = 1.0, camera=None) -> Light:
    """A new white light at :func:`new_light_position`; a directional one shines from
    there towards the scene's centre."""
    if len(scene.lights) >= MAX_LIGHTS:
        raise ValueError(f"at most {MAX_LIGHTS} lights are supported")
    ruled(rules.choice, "light type", LIGHT_TYPES)(kind)
    position = new_light_position(center, radius, camera)
    direction = tuple(float(c) for c in np.subtract(center, position))
    if not any(direction):
        direction = (-1.0, -1.0, -1.0)
    light = Light(
        kind,
        position=position,
        direction=direction,
        color=(1.0, 1.0, 1.0),
        intensity=1.0,
        attenuation=Attenuation("none", (1.0, 0.09, 0.032)),
    )
    scene.lights.append(light)
    return light


def remove_light(scene: Scene, index: int) -> None:
    if not 0 <= index < len(scene.lights):
        raise ValueError(f"no light {index}")
    del scene.lights[index]
