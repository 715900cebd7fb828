"""Scene data: plain dataclasses, each checked by its fields' rules when made or changed.

A scene file is read into them by viewer/io/scene_load.py, through the same rules; an
object's mesh is loaded by viewer/io/scene_meshes.py.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, fields
from functools import partial

import numpy as np

from . import rules, transforms
from .errors import SceneError
from .mesh.meshes import Mesh
from .rules import Checked, instance_of, list_of
from .surface import Material, Part, part_keys

SPECULAR_MODELS = ("phong", "blinn")
SHADING_MODES = ("fragment", "vertex")
ATTENUATION_MODELS = ("none", "physical", "plausible")
LIGHT_TYPES = ("point", "directional")
MATERIAL_SOURCES = ("scene", "file")  # [[objects]] materials: the scene's table alone, or the mesh file's
MATERIAL_FIELDS = ("ka", "kd", "ks", "shininess")
MSAA_SAMPLES = (1, 2, 4, 8)
MAX_IMAGE_SIZE = 8192
# Same order as the shader's point-light uniform block (viewer/renderer/uniforms.py).
MAX_LIGHTS = 64

RGB = tuple[float, float, float]


# Every dataclass below checks its fields by FIELD_RULES when made or changed (viewer/rules.py);
# the loader reads a file's fields through the same tables, so code and TOML share one rulebook.


@dataclass
class RenderSettings(Checked):
    FIELD_PREFIX = "render."
    FIELD_RULES = {
        "size": partial(rules.image_size, largest=MAX_IMAGE_SIZE),
        "specular": partial(rules.choice, options=SPECULAR_MODELS),
        "shading": partial(rules.choice, options=SHADING_MODES),
        "background": rules.color,
        "samples": partial(rules.integer, allowed=MSAA_SAMPLES),
    }

    size: tuple[int, int] = (640, 480)
    specular: str = "blinn"
    shading: str = "fragment"
    background: RGB = (0.0, 0.0, 0.0)
    samples: int = 1  # MSAA samples per pixel (1 = off)


@dataclass
class Camera(Checked):
    FIELD_PREFIX = "camera."
    FIELD_RULES = {
        "eye": rules.vector,
        "target": rules.vector,
        "up": partial(rules.vector, nonzero=True),
        "fov_y": partial(rules.number, exclusive_min=0.0, maximum=179.0),
        "near": partial(rules.number, exclusive_min=0.0),
        "far": partial(rules.number, exclusive_min=0.0),
    }
    CROSS_FIELDS = frozenset(("eye", "target", "up", "near", "far"))

    eye: tuple[float, float, float] = (0.0, 0.0, 4.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 40.0
    near: float = 0.1
    far: float = 100.0

    def check_together(self) -> None:
        if self.far <= self.near:
            raise self.refuse("far", f"must be greater than near ({self.near:g}), got {self.far:g}")
        problem = camera_orientation_problem(self.eye, self.target, self.up)
        if problem:
            raise self.refuse(problem[0].removeprefix(self.FIELD_PREFIX), problem[1])

    def refusal_for(self, name: str, exc: SceneError) -> SceneError:
        if name == "near" and exc.field == "camera.far":  # the rule is far's; near was edited
            return self.refuse("near", f"must be less than far ({self.far:g}), got {self.near:g}")
        return exc

    def view_matrix(self) -> np.ndarray:
        """look_at(eye, target, up); a camera built in code without an orientation (the loader
        refuses one) raises SceneError here rather than giving both renderers a NaN matrix."""
        problem = camera_orientation_problem(self.eye, self.target, self.up)
        if problem:
            raise SceneError(None, *problem)
        return transforms.look_at(self.eye, self.target, self.up)

    def projection_matrix(self, aspect: float) -> np.ndarray:
        return transforms.perspective(self.fov_y, aspect, self.near, self.far)


def camera_orientation_problem(eye, target, up) -> tuple[str, str] | None:
    """(field, message) when eye, target and up define no view orientation, else None."""
    view = np.subtract(target, eye)
    if np.linalg.norm(view) <= 1e-12 * max(1.0, np.linalg.norm(eye)):
        return "camera.target", "must differ from eye (the view direction is undefined)"
    up = np.asarray(up, dtype=float)
    if not up.any():
        return "camera.up", "must not be the zero vector"
    sine = np.linalg.norm(np.cross(view, up)) / (np.linalg.norm(view) * np.linalg.norm(up))
    if sine < 1e-6:
        return "camera.up", "must not be parallel to the view direction (target - eye)"
    return None


@dataclass
class Attenuation(Checked):
    """F_att(d): none = 1; physical = 1/d^2; plausible = 1/(F0 + F1 d + F2 d^2)."""

    FIELD_RULES = {
        "model": partial(rules.choice, options=ATTENUATION_MODELS),
        "coefficients": partial(rules.vector, minimum=0.0),
    }
    CROSS_FIELDS = frozenset(("model", "coefficients"))

    def check_together(self) -> None:
        try:
            rules.coefficients(self.coefficients, self.model)
        except rules.RuleError as exc:
            raise self.refuse("coefficients", str(exc)) from None

    model: str = "none"
    coefficients: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def polynomial(self) -> tuple[float, float, float]:
        """(F0, F1, F2) with F_att = 1/(F0 + F1 d + F2 d^2) for every model."""
        if self.model == "none":
            return (1.0, 0.0, 0.0)
        if self.model == "physical":
            return (0.0, 0.0, 1.0)
        return tuple(self.coefficients)


# What a light of each type does not use (and a scene file cannot hold for it).
INACTIVE_LIGHT_FIELDS = {"point": ("direction",), "directional": ("position", "attenuation")}


def _compared(obj, skip=()) -> tuple:
    """The dataclass fields of ``obj`` that take part in equality, less ``skip``."""
    return tuple(getattr(obj, f.name) for f in fields(obj) if f.compare and f.name not in skip)


def _light_attenuation(value) -> Attenuation:
    """A light's attenuation: an Attenuation, or its model's name as a scene file writes it
    (with the file's default coefficients)."""
    if isinstance(value, str):
        return Attenuation(rules.choice(value, ATTENUATION_MODELS), POINT_COEFFICIENTS)
    return instance_of(Attenuation, "a model name or an Attenuation")(value)


POINT_COEFFICIENTS = (1.0, 0.09, 0.032)  # a point light's F0, F1, F2 where a file gives none
EYE_COEFFICIENTS = (1.0, 0.0, 0.01)


@dataclass
class Light(Checked):
    """A point or directional light. ``Light("point", position=[3, 2, 3], attenuation="physical")``
    is checked as a scene file's [[lights]] table is."""

    FIELD_RULES = {
        "type": partial(rules.choice, options=LIGHT_TYPES),
        "position": rules.vector,
        "direction": rules.direction,
        "color": rules.color,
        "intensity": rules.intensity,
        "attenuation": _light_attenuation,
        "enabled": rules.boolean,
    }

    type: str = "point"
    position: tuple[float, float, float] = (3.0, 3.0, 3.0)
    direction: tuple[float, float, float] = (-1.0, -1.0, -1.0)  # the way the light travels
    color: RGB = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    attenuation: Attenuation = field(default_factory=lambda: Attenuation("none", POINT_COEFFICIENTS))
    enabled: bool = True

    @property
    def radiance(self) -> np.ndarray:
        """L_s = color * intensity."""
        return np.asarray(self.color, dtype=float) * self.intensity

    def __eq__(self, other):
        """Lights are equal when they light a scene alike: the fields their type does not use
        (a point light's direction; a directional light's position and attenuation) are
        ignored, as a scene file has no place for them."""
        if not isinstance(other, Light):
            return NotImplemented
        skip = INACTIVE_LIGHT_FIELDS.get(self.type, ())
        return _compared(self, skip) == _compared(other, skip)


def _material(value) -> Material:
    """An object's material: a Material, or a dict of its fields as [objects.material] holds them."""
    if isinstance(value, dict):
        unknown = sorted(set(value) - set(MATERIAL_FIELDS))
        if unknown:
            raise rules.RuleError(f"unknown field {unknown[0]!r}; expected one of {', '.join(MATERIAL_FIELDS)}")
        return Material(**value)
    return instance_of(Material, "a Material or a table of ka, kd, ks, shininess")(value)


def _overrides(value):
    if value is None:
        return None
    if not isinstance(value, (list, tuple)) or any(name not in MATERIAL_FIELDS for name in value):
        raise rules.RuleError(f"must be None or names among {', '.join(MATERIAL_FIELDS)}, got {rules.describe(value)}")
    return tuple(value)


@dataclass
class SceneObject(Checked):
    """One mesh in the scene. Built in code, ``SceneObject("builtin:sphere")`` is a unit sphere
    at the origin with the default Material; its geometry loads on first render (or give
    ``geometry``). ``materials="file"`` draws the mesh file's own materials (``parts``).
    Checked as a scene file's [[objects]] table is: ``scale=2.0`` is (2.0, 2.0, 2.0)."""

    FIELD_RULES = {
        "mesh": rules.text,
        "translate": rules.vector,
        "rotate": rules.vector,
        "scale": rules.scale,
        "smooth": rules.boolean,
        "material": _material,
        "materials": partial(rules.choice, options=MATERIAL_SOURCES),
        "material_overrides": _overrides,
    }

    mesh: str
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    smooth: bool = True
    material: Material = field(default_factory=Material)
    geometry: Mesh | None = field(default=None, compare=False)  # resolved by load_scene
    materials: str = "scene"  # "scene": ``material`` alone; "file": the parts' own (MATERIAL_SOURCES)
    material_overrides: tuple[str, ...] | None = None  # with "file": the fields [objects.material] gave
    # with "file": [objects.parts.KEY] tables, part_keys(parts) -> {field: value}, over the object's overrides
    part_materials: dict[str, dict] = field(default_factory=dict)
    parts: list[Part] = field(default_factory=list, compare=False)  # with "file": resolved by load_scene
    # The mesh file's absolute path (None for built-ins); set by the loader, so a scene
    # saved elsewhere can name the same file by another relative path.
    mesh_file: str | None = field(default=None, compare=False, repr=False)
    # A mesh that exists only in memory (a trimesh, arrays): smooth -> (geometry, parts), as
    # the file would be read again for a mesh that has one (set_smooth).
    rebuild: object = field(default=None, compare=False, repr=False)

    def model_matrix(self) -> np.ndarray:
        return transforms.model_matrix(self.translate, self.rotate, self.scale)

    def drawables(self) -> list[tuple[Mesh, Material]]:
        """(mesh, material) pairs to draw: the parts, each with the overridden fields taken from
        ``material``, or the whole geometry with ``material``."""
        if self.materials == "file" and self.parts:
            return [(p.geometry, self.part_material(k)) for k, p in enumerate(self.parts)]
        return [(self.geometry, self.material)]

    def set_material_field(self, name: str, value) -> None:
        """Set material field ``name`` (MATERIAL_FIELDS) for the whole object: the scene's material,
        or with the file's materials an override of every part's (saved in [objects.material];
        a part's own table gives that field up)."""
        setattr(self.material, name, value)
        if self.materials == "file":
            given = set(self.material_overrides or ()) | {name}
            self.material_overrides = tuple(f for f in MATERIAL_FIELDS if f in given)
            self.part_materials = {
                key: {f: v for f, v in own.items() if f != name}
                for key, own in self.part_materials.items()
                if set(own) - {name}
            }

    def part_material(self, index: int) -> Material:
        """Part ``index``'s material as drawn: the file's, then the fields [objects.material] gives,
        then those of its own [objects.parts.KEY] table."""
        drawn = self.parts[index].material.overridden(self.material, self.material_overrides or ())
        own = self.part_materials.get(part_keys(self.parts)[index]) if self.part_materials else None
        return drawn.overridden(Material(**own), tuple(own)) if own else drawn

    def __eq__(self, other):
        """Objects are equal when they place the same mesh (the same file, however its path
        is spelled) the same way with the same material."""
        if not isinstance(other, SceneObject):
            return NotImplemented
        return (self.mesh_file or self.mesh, self._drawn_material(), *_compared(self, ("mesh", "material"))) == (
            other.mesh_file or other.mesh,
            other._drawn_material(),
            *_compared(other, ("mesh", "material")),
        )

    def _drawn_material(self):
        """What of ``material`` is drawn: all of it, or with the file's materials only the
        fields that override them (the others are not used, and a scene file cannot hold them)."""
        if self.materials == "file":
            return tuple(getattr(self.material, name) for name in self.material_overrides or ())
        return self.material


@dataclass
class Scene(Checked):
    """A whole scene. ``Scene()`` has the defaults of an empty scene file: RenderSettings
    (640x480, Blinn, per fragment), Camera (eye (0, 0, 4) looking at the origin), ambient 0.05
    and one white point light at (3, 3, 3), there only while no light is added (as in a file
    without [[lights]]). Build it with ``add_mesh``, ``add_light`` and ``frame``, methods that
    viewer/api/build.py gives it (they need the inputs and the view's fit, which need this
    module); every part is checked by the scene file's rules."""

    FIELD_RULES = {
        "objects": list_of(SceneObject, "SceneObjects"),
        "render": instance_of(RenderSettings, "a RenderSettings"),
        "camera": instance_of(Camera, "a viewer.Camera"),
        "ambient": rules.color,
        "eye_attenuation": instance_of(Attenuation, "an Attenuation"),
        "lights": list_of(Light, "lights", MAX_LIGHTS),
        "uniforms": rules.uniforms_table,
    }

    objects: list[SceneObject] = field(default_factory=list)
    render: RenderSettings = field(default_factory=RenderSettings)
    camera: Camera = field(default_factory=Camera)
    ambient: RGB = (0.05, 0.05, 0.05)
    eye_attenuation: Attenuation = field(default_factory=lambda: Attenuation("none", EYE_COEFFICIENTS))
    lights: list[Light] = field(default_factory=lambda: [Light()])
    # [uniforms]: a custom shader's user uniforms, name -> value as written (viewer/renderer/user_uniforms.py)
    uniforms: dict = field(default_factory=dict)
    # Where the scene came from: not part of what it is (equality ignores them).
    path: str | None = field(default=None, compare=False)
    source_text: str | None = field(default=None, compare=False, repr=False)  # the TOML as read
    # True while ``lights`` is the default light of a file without [[lights]]: add_light replaces it.
    implicit_light: bool = field(default=True, compare=False, repr=False)

    def copy(self) -> Scene:
        """A deep copy that shares the (read-only) mesh arrays."""
        memo = {id(o.geometry): o.geometry for o in self.objects if o.geometry is not None}
        for o in self.objects:
            for part in o.parts:
                memo[id(part.geometry)] = part.geometry
            for material in [o.material] + [p.material for p in o.parts]:
                memo.update({id(t): t for t in material.maps().values()})
        return copy.deepcopy(self, memo)

    def drawables(self) -> list[tuple[int, Mesh, Material]]:
        """(object index, mesh, material) of every part drawn, in drawing order."""
        return [(i, mesh, material) for i, obj in enumerate(self.objects) for mesh, material in obj.drawables()]

    @property
    def active_lights(self) -> list[Light]:
        return [light for light in self.lights if light.enabled]
