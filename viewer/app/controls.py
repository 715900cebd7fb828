"""What the viewer shows, as plain data (no GL, no imgui): view options and the controls.

Every panel widget is a :class:`Control`: a getter and a validating setter on the live
:class:`~viewer.scene.Scene`. The panel draws them; the tests set them the same way and
check the frame against the reference. A setter either applies a valid value or raises
``ValueError`` with a one-line message, so the scene stays something the scene loader
would accept.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import rules
from ..errors import ViewerError
from ..scene import (
    ATTENUATION_MODELS,
    LIGHT_TYPES,
    MAX_LIGHTS,
    SHADING_MODES,
    SPECULAR_MODELS,
    Attenuation,
    Light,
    Scene,
)
from ..surface import Material

SHININESS_SLIDER_MAX = 1e4  # the log slider's range; typed values may go up to rules.MAX_SHININESS


@dataclass
class ViewOptions:
    split: bool = False  # Phong on the left, Blinn on the right
    divider: float = 0.5  # share of the width on the Phong side
    vectors: bool = False  # vector overlay: a click picks a surface point
    error_view: bool = False  # heat map of |GPU - reference|
    error_scale: int = 2  # the reference renders at 1/error_scale of the view size
    uber: bool = False  # draw with the all-features uber shader
    markers: bool = True  # light markers in the scene
    help: bool = False
    panel: bool = True
    continuous: bool = False  # redraw every frame (for FPS); else only on change
    screenshot_at_window_size: bool = True
    screenshot_size: tuple[int, int] = (1920, 1080)
    screenshot_dir: str = "."
    monochrome: set = field(default_factory=set)  # control keys edited as one grey value
    orbit_speed: float = 1.0  # times camera.ORBIT_RADIANS_PER_PIXEL
    panel_share: float | None = None  # the panel's share of the window's width, once the user dragged its edge
    term: str = "all"  # term view: all | ambient | diffuse | specular | light:N
    exposure: float = 0.0  # display and screenshot PNGs: stops (viewer/tonemap.py)
    tonemap: str = "clamp"  # clamp | reinhard | aces
    plots: bool = False  # the Plots section starts open


@dataclass
class Control:
    key: str  # stable id, e.g. "objects[0].material.kd"
    label: str
    kind: str  # "choice" | "bool" | "color" | "float" | "vec3"
    get: Callable[[], Any]
    set: Callable[[Any], None]
    group: str = ""
    options: tuple = ()  # choice: the values; labels in option_labels
    option_labels: tuple = ()
    minimum: float = 0.0
    maximum: float = 0.0  # 0 = unbounded
    logarithmic: bool = False
    speed: float = 0.01
    section: str = ""  # a heading the panel draws before the first control of a section


# Fields that never change the picture (every other dataclass field does, new ones included).
SIGNATURE_IGNORES = {("Scene", "path")}


# The modules whose dataclasses make up a scene (Material and Part live in viewer/surface.py).
SCENE_MODULES = (Scene.__module__, Material.__module__)


def _signature_of(value):
    if dataclasses.is_dataclass(value) and type(value).__module__ in SCENE_MODULES:
        name = type(value).__name__
        return (name,) + tuple(
            _signature_of(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if (name, f.name) not in SIGNATURE_IGNORES
        )
    if isinstance(value, (list, tuple)):
        return tuple(_signature_of(v) for v in value)
    if isinstance(value, dict):  # an object's part_materials, the scene's [uniforms]
        return tuple(sorted((k, _signature_of(v)) for k, v in value.items()))
    if isinstance(value, (str, int, float, bool, type(None))):
        return value
    return ("id", id(value))  # a mesh: read-only once loaded, so its identity says it all


def scene_signature(scene: Scene) -> tuple:
    """Everything about ``scene`` that changes its picture, as a hashable tuple: every field
    of the scene's dataclasses, walked recursively (meshes by identity), but SIGNATURE_IGNORES."""
    return _signature_of(scene)


# --- validation: viewer/rules.py's rules, the control's label in front of the message -----


def _ruled(rule, what: str, *args):
    """A converter that applies ``rule`` and says which control refused what."""

    def convert(value):
        try:
            return rule(value, *args)
        except rules.RuleError as exc:
            raise ValueError(f"{what}: {exc}") from None

    return convert


def _clamped(rule, what: str, low: float, high: float = math.inf):
    """``rule`` after clamping into [low, high]: a drag past a limit stops at it (a typed
    NaN or a non-number is still refused by the rule)."""
    check = _ruled(rule, what)

    def convert(value):
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            value = min(max(float(value), low), high)
        return check(value)

    return convert


def _coefficients(value, model: str, what: str) -> tuple[float, float, float]:
    return _ruled(rules.coefficients, what, model)(value)


# --- controls ---------------------------------------------------------------------


def _setter(obj, attribute: str, convert: Callable[[Any], Any]):
    def set_value(value):
        setattr(obj, attribute, convert(value))

    return set_value


def scene_controls(scene: Scene, options: ViewOptions) -> list[Control]:
    """The panel's controls for ``scene`` (rebuilt when lights or objects are added or removed)."""
    controls = [
        Control(
            "render.specular",
            "specular model",
            "choice",
            lambda: scene.render.specular,
            _setter(scene.render, "specular", _ruled(rules.choice, "specular model", SPECULAR_MODELS)),
            group="Shading",
            options=("phong", "blinn"),
            option_labels=("Phong", "Blinn"),
        ),
        Control(
            "render.shading",
            "shading",
            "choice",
            lambda: scene.render.shading,
            _setter(scene.render, "shading", _ruled(rules.choice, "shading", SHADING_MODES)),
            group="Shading",
            options=("fragment", "vertex"),
            option_labels=("per fragment", "Gouraud"),
        ),
        Control(
            "view.uber",
            "uber shader (all features, switched by uniforms)",
            "bool",
            lambda: options.uber,
            _setter(options, "uber", bool),
            group="Shading",
        ),
        Control(
            "ambient",
            "ambient L_a",
            "color",
            lambda: scene.ambient,
            _setter(scene, "ambient", _ruled(rules.color, "ambient L_a")),
            group="Shading",
        ),
    ]
    eye = scene.eye_attenuation

    def set_eye_model(value):
        model = _ruled(rules.choice, "eye attenuation", ATTENUATION_MODELS)(value)
        _coefficients(eye.coefficients, model, "eye attenuation")
        eye.model = model

    controls += [
        Control(
            "eye_attenuation.model",
            "eye attenuation",
            "choice",
            lambda: eye.model,
            set_eye_model,
            group="Shading",
            options=ATTENUATION_MODELS,
            option_labels=ATTENUATION_MODELS,
        ),
        Control(
            "eye_attenuation.coefficients",
            "eye F0 F1 F2",
            "vec3",
            lambda: eye.coefficients,
            _setter(eye, "coefficients", lambda v: _coefficients(v, eye.model, "eye attenuation")),
            group="Shading",
            minimum=0.0,
            speed=0.005,
        ),
    ]
    for i, obj in enumerate(scene.objects):
        controls += object_controls(i, obj)
    for j, light in enumerate(scene.lights):
        controls += light_controls(j, light)
    return controls


MATERIAL_LABELS = (("ka", "k_a ambient"), ("kd", "k_d diffuse"), ("ks", "k_s specular"), ("shininess", "shininess"))


def _material_converter(name: str, label: str):
    if name == "shininess":
        return _clamped(rules.shininess, "shininess", 0.0, rules.MAX_SHININESS)
    return _ruled(rules.color, label)


def _material_control(key: str, name: str, label: str, get, put, group: str, section: str = "") -> Control:
    """One material field's control: ``get()`` the value drawn, ``put(value)`` the checked value."""
    convert = _material_converter(name, label)

    def set_value(value):
        put(convert(value))

    if name == "shininess":
        return Control(
            key,
            label,
            "float",
            get,
            set_value,
            group=group,
            minimum=0.0,
            maximum=SHININESS_SLIDER_MAX,
            logarithmic=True,
            section=section,
        )
    return Control(key, label, "color", get, set_value, group=group, section=section)


def _maps_note(material) -> str:
    """What of a file material multiplies its factors: maps, vertex colours (an edit of that
    field replaces them, as an [objects.material] field does)."""
    inputs = [f"{name} map" for name in material.maps()] + (["vertex colours"] if material.vertex_colors else [])
    return f": factors x {', '.join(inputs)} (an edit of that field replaces them)" if inputs else ""


def object_controls(i: int, obj) -> list[Control]:
    """An object's material and smooth controls. With the scene's material: its fields. With its
    mesh file's materials, each control shows the material drawn; an edit becomes an override
    saved as the file's material is: one part's -> [objects.material], a part of several ->
    [objects.parts.KEY] (viewer.scene.part_keys)."""
    from ..scene import MATERIAL_FIELDS, part_keys

    group = f"Object {i}: {obj.mesh}"
    controls = []
    if obj.materials == "file" and len(obj.parts) > 1:
        for k, (key, part) in enumerate(zip(part_keys(obj.parts), obj.parts)):
            section = f"part {k + 1}: {part.name or key}{_maps_note(part.material)}"

            def put(value, key=key, name=None):
                given = dict(obj.part_materials.get(key, {}))
                given[name] = value
                obj.part_materials = {**obj.part_materials, key: given}

            for name, label in MATERIAL_LABELS:
                controls.append(
                    _material_control(
                        f"objects[{i}].parts.{key}.{name}",
                        name,
                        label,
                        (lambda k=k, name=name: getattr(obj.part_material(k), name)),
                        (lambda value, put=put, name=name: put(value, name=name)),
                        group,
                        section if name == "ka" else "",
                    )
                )
    elif obj.materials == "file" and obj.parts:
        given = set(obj.material_overrides or ())
        section = (
            ""
            if given == set(MATERIAL_FIELDS)
            # all set here: nothing of the file's is drawn
            else (
                f"material from the file{'; ' + ', '.join(f for f in MATERIAL_FIELDS if f in given) + ' set here' if given else ''}"
                f"{_maps_note(obj.parts[0].material)}"
            )
        )

        for name, label in MATERIAL_LABELS:
            controls.append(
                _material_control(
                    f"objects[{i}].material.{name}",
                    name,
                    label,
                    (lambda name=name: getattr(obj.part_material(0), name)),
                    (lambda value, name=name: obj.set_material_field(name, value)),
                    group,
                    section if name == "ka" else "",
                )
            )
    else:
        for name, label in MATERIAL_LABELS:
            controls.append(
                _material_control(
                    f"objects[{i}].material.{name}",
                    name,
                    label,
                    (lambda name=name: getattr(obj.material, name)),
                    (lambda value, name=name: setattr(obj.material, name, value)),
                    group,
                )
            )

    def set_smooth(value):
        from ..io.scene_meshes import set_smooth as reshade

        try:
            reshade(obj, _ruled(rules.boolean, "smooth normals")(value))
        except ViewerError as exc:
            raise ValueError(f"smooth normals: {exc}") from None

    controls.append(
        Control(
            f"objects[{i}].smooth",
            "smooth normals (off: flat faces)",
            "bool",
            lambda: obj.smooth,
            set_smooth,
            group=group,
        )
    )
    return controls


def light_controls(j: int, light: Light) -> list[Control]:
    group = f"Light {j}"
    att = light.attenuation

    def set_model(value):
        model = _ruled(rules.choice, "attenuation", ATTENUATION_MODELS)(value)
        _coefficients(att.coefficients, model, "attenuation")
        att.model = model

    controls = [
        Control(
            f"lights[{j}].enabled", "on", "bool", lambda: light.enabled, _setter(light, "enabled", bool), group=group
        ),
        Control(
            f"lights[{j}].type",
            "type",
            "choice",
            lambda: light.type,
            _setter(light, "type", _ruled(rules.choice, "light type", LIGHT_TYPES)),
            group=group,
            options=LIGHT_TYPES,
            option_labels=LIGHT_TYPES,
        ),
        Control(
            f"lights[{j}].color",
            "colour",
            "color",
            lambda: light.color,
            _setter(light, "color", _ruled(rules.color, "light colour")),
            group=group,
        ),
        Control(
            f"lights[{j}].intensity",
            "intensity",
            "float",
            lambda: light.intensity,
            _setter(light, "intensity", _clamped(rules.intensity, "intensity", 0.0)),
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
            _setter(light, "position", _ruled(rules.vector, "light position")),
            group=group,
            speed=0.02,
        ),
        Control(
            f"lights[{j}].direction",
            "direction",
            "vec3",
            lambda: light.direction,
            _setter(light, "direction", _ruled(rules.direction, "light direction")),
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
            _setter(att, "coefficients", lambda v: _coefficients(v, att.model, "attenuation")),
            group=group,
            minimum=0.0,
            speed=0.005,
        ),
    ]
    return controls


def control_applies(control: Control, scene: Scene) -> bool:
    """Whether a control matters for the scene as it is (the panel hides the others):
    position and attenuation for point lights, direction for directional ones, F0 F1 F2
    only for the plausible model."""
    key = control.key
    if key.startswith("lights["):
        light = scene.lights[int(key[7 : key.index("]")])]
        if key.endswith((".position", ".attenuation")):
            return light.type == "point"
        if key.endswith(".direction"):
            return light.type == "directional"
        if key.endswith(".coefficients"):
            return light.type == "point" and light.attenuation.model == "plausible"
    if key == "eye_attenuation.coefficients":
        return scene.eye_attenuation.model == "plausible"
    return True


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
    _ruled(rules.choice, "light type", LIGHT_TYPES)(kind)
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
