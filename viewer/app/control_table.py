"""The controls of a scene: render settings, each object's material, each light's
(:mod:`viewer.app.lights`): the panel's sections draw them, tests set them. The table of the
live scene is rebuilt when lights or objects come or go (:class:`ControlTable`).

A setter either applies a valid value or raises ``ValueError`` with a one-line message
naming the control, so the scene stays something the scene loader would accept.
"""

from __future__ import annotations

from .. import rules
from ..errors import ViewerError
from ..scene import (
    ATTENUATION_MODELS,
    SHADING_MODES,
    SPECULAR_MODELS,
    Scene,
)
from .camera import scene_bounds
from .controls import Control, ViewOptions, clamped, coefficients, ruled, setter
from .lights import add_light, light_controls, remove_light

SHININESS_SLIDER_MAX = 1e4  # the log slider's range; typed values may go up to rules.MAX_SHININESS


def scene_controls(scene: Scene, options: ViewOptions) -> list[Control]:
    """The panel's controls for ``scene`` (rebuilt when lights or objects are added or removed)."""
    controls = [
        Control(
            "render.specular",
            "specular model",
            "choice",
            lambda: scene.render.specular,
            setter(scene.render, "specular", ruled(rules.choice, "specular model", SPECULAR_MODELS)),
            group="Shading",
            options=("phong", "blinn"),
            option_labels=("Phong", "Blinn"),
        ),
        Control(
            "render.shading",
            "shading",
            "choice",
            lambda: scene.render.shading,
            setter(scene.render, "shading", ruled(rules.choice, "shading", SHADING_MODES)),
            group="Shading",
            options=("fragment", "vertex"),
            option_labels=("per fragment", "Gouraud"),
        ),
        Control(
            "view.uber",
            "uber shader (all features, switched by uniforms)",
            "bool",
            lambda: options.uber,
            setter(options, "uber", bool),
            group="Shading",
        ),
        Control(
            "ambient",
            "ambient L_a",
            "color",
            lambda: scene.ambient,
            setter(scene, "ambient", ruled(rules.color, "ambient L_a")),
            group="Shading",
        ),
    ]
    eye = scene.eye_attenuation

    def set_eye_model(value):
        model = ruled(rules.choice, "eye attenuation", ATTENUATION_MODELS)(value)
        coefficients(eye.coefficients, model, "eye attenuation")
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
            setter(eye, "coefficients", lambda v: coefficients(v, eye.model, "eye attenuation")),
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
        return clamped(rules.shininess, "shininess", 0.0, rules.MAX_SHININESS)
    return ruled(rules.color, label)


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
            reshade(obj, ruled(rules.boolean, "smooth normals")(value))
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


class ControlTable:
    """A part of :class:`~viewer.app.app.App` (``app.controls``): the controls of the live scene
    and of the view's camera, rebuilt when the scene gains or loses objects or lights or is
    replaced. Iterating gives them in the panel's order. Given the document, the view options,
    the orbit camera (its controls), ``message(text, level)`` (a refused value) and the frame
    clock (an applied one asks for a frame)."""

    def __init__(self, document, options: ViewOptions, orbit, message, clock):
        self.document, self.options, self.orbit, self._message, self._clock = document, options, orbit, message, clock
        self._shape = None
        self.refresh()

    def _scene_shape(self) -> tuple:
        scene = self.document.scene
        return (len(scene.objects), len(scene.lights), id(scene))

    def refresh(self) -> None:
        """The table again if the scene's shape changed since it was built."""
        from .ui.camera_controls import camera_controls

        if self._scene_shape() != self._shape:
            self._controls = scene_controls(self.document.scene, self.options) + camera_controls(self.orbit)
            self._shape = self._scene_shape()

    def __iter__(self):
        self.refresh()
        return iter(self._controls)

    def get(self, key: str) -> Control:
        for c in self:
            if c.key == key:
                return c
        raise KeyError(key)

    def set(self, key: str, value, report: bool = True) -> bool:
        """Apply ``value`` to the control ``key``; False (and a message, if ``report``) if it was refused."""
        try:
            self.get(key).set(value)
        except ValueError as exc:
            if report:
                self._message(str(exc), "error")
            return False
        self._clock.dirty = True
        return True

    def add_light(self, kind: str, camera) -> bool:
        """A new light where it visibly lights the scene from ``camera`` (:func:`add_light`); False
        (and a message) if the scene has no room for one."""
        scene = self.document.scene
        center, radius = scene_bounds(scene)
        self._clock.dirty = True
        try:
            add_light(scene, kind, center, radius, camera)
        except ValueError as exc:
            self._message(str(exc), "error")
            return False
        self._message(f"light {len(scene.lights)} added ({kind})")  # an older line may count lights
        return True

    def remove_light(self, index: int) -> bool:
        scene = self.document.scene
        self._clock.dirty = True
        try:
            remove_light(scene, index)
        except ValueError as exc:
            self._message(str(exc), "error")
            return False
        self._message(f"light {index + 1} removed ({len(scene.lights)} left)")
        return True
