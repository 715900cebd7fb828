"""Scene data: plain dataclasses, loaded from TOML and validated in full.

A scene either loads completely or raises :class:`SceneError` naming the file
and the field; nothing is half-loaded. Loading is plain TOML and data only:
no code in a scene file is ever run.
"""

from __future__ import annotations

import copy
import os
import tomllib
from dataclasses import dataclass, field, fields
from functools import partial

import numpy as np

from . import rules, transforms
from .errors import MeshError, SceneError
from .io.textures import WARNING_CONTEXT
from .mesh.meshes import Mesh, load_mesh, resolve_mesh_path
from .rules import Checked, instance_of, list_of
from .surface import Material, Part, part_keys
from .table_reader import TableReader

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


# --- sections -------------------------------------------------------------------
# Each field is read through its class's FIELD_RULES (r.field), so a file's refusal names the
# file and the field's path; the object is then made by the same class, whose rules between
# fields (far > near, ...) refuse with the same words (r.make).


def _read_attenuation(r: TableReader, model_key: str, default_coefficients) -> Attenuation:
    model = r.field(Attenuation, model_key, "none", rule_name="model")
    coefficients = r.field(Attenuation, "coefficients", default_coefficients)
    return r.make(Attenuation, model=model, coefficients=coefficients, renamed={"model": model_key})


def _read_render(r: TableReader) -> RenderSettings:
    r.check_keys({"size", "specular", "shading", "background", "samples"})
    defaults = RenderSettings()
    return r.make(
        RenderSettings,
        **{
            name: r.field(RenderSettings, name, _as_written(getattr(defaults, name)))
            for name in ("size", "specular", "shading", "background", "samples")
        },
    )


def _as_written(value):
    return list(value) if isinstance(value, tuple) else value


def _read_camera(r: TableReader) -> Camera:
    names = ("eye", "target", "up", "fov_y", "near", "far")
    r.check_keys(set(names))
    defaults = Camera()
    return r.make(Camera, **{name: r.field(Camera, name, _as_written(getattr(defaults, name))) for name in names})


def validate_camera(camera: Camera) -> Camera:
    """``camera`` checked by the rules of a scene file's [camera] (a :class:`SceneError`
    names the field, e.g. ``camera.far``); returns it as the loader would read it."""
    table = {
        f.name: list(getattr(camera, f.name))
        if isinstance(getattr(camera, f.name), (tuple, list, np.ndarray))
        else getattr(camera, f.name)
        for f in fields(camera)
    }
    return _read_camera(TableReader(None, table, "camera"))


def _read_light(r: TableReader) -> Light:
    kind = r.field(Light, "type", "point")
    common = {"type", "color", "intensity", "enabled"}
    values = {
        "type": kind,
        "color": r.field(Light, "color", 1.0),
        "intensity": r.field(Light, "intensity", 1.0),
        "enabled": r.field(Light, "enabled", True),
    }
    if kind == "point":
        r.check_keys(common | {"position", "attenuation", "coefficients"})
        values.update(
            position=r.field(Light, "position", list(Light().position)),
            attenuation=_read_attenuation(r, "attenuation", list(POINT_COEFFICIENTS)),
        )
    else:
        r.check_keys(common | {"direction"})
        if "direction" not in r.table:
            r.fail("direction", "is required for a directional light")
        values["direction"] = r.field(Light, "direction", None)
    return r.make(Light, **values)


def _read_uniforms(r: TableReader) -> dict:
    """[uniforms]: a custom shader's user uniforms, name -> value as written (checked against
    the program's declarations when it draws: viewer/renderer/user_uniforms.py)."""
    for key in r.table:
        r.rule(key, lambda _, key=key: rules.uniform_name(key), None)
    return {key: r.rule(key, rules.uniform_value, None) for key in r.table}


def _read_material(r: TableReader) -> Material:
    r.check_keys(set(MATERIAL_FIELDS))
    defaults = Material()
    return r.make(
        Material, **{name: r.field(Material, name, _as_written(getattr(defaults, name))) for name in MATERIAL_FIELDS}
    )


def _read_object(r: TableReader, base_dir: str, file: str | None, load_meshes: bool = True) -> SceneObject:
    r.check_keys({"mesh", "translate", "rotate", "scale", "smooth", "material", "materials", "parts"})
    if "mesh" not in r.table:
        r.fail("mesh", "is required")
    mesh_spec = r.field(SceneObject, "mesh", None)
    obj = r.make(
        SceneObject,
        mesh=mesh_spec,
        translate=r.field(SceneObject, "translate", [0.0, 0.0, 0.0]),
        rotate=r.field(SceneObject, "rotate", [0.0, 0.0, 0.0]),
        scale=r.field(SceneObject, "scale", 1.0),
        smooth=r.field(SceneObject, "smooth", True),
        material=_read_material(r.sub("material")),
        materials=r.field(SceneObject, "materials", "scene"),
    )
    if obj.materials == "file":
        given = r.table.get("material", {})
        obj.material_overrides = tuple(name for name in MATERIAL_FIELDS if name in given) or None
    obj.part_materials = _read_part_materials(r, obj.materials)
    if not mesh_spec.startswith("builtin:"):
        obj.mesh_file = os.path.abspath(resolve_mesh_path(mesh_spec, base_dir))
    if not load_meshes:
        return obj
    token = WARNING_CONTEXT.set(f"{file}: {r.name('mesh')}" if file else r.name("mesh"))
    try:
        resolve_geometry(obj, base_dir, where=file)
    except MeshError as exc:
        raise mesh_field_error(exc, file, r.name("mesh")) from None
    finally:
        WARNING_CONTEXT.reset(token)
    keys = part_keys(obj.parts)
    for key in obj.part_materials:
        if key not in keys:
            r.sub("parts").fail(key, f"the mesh has no such part; its parts: {', '.join(keys) or 'none'}")
    return obj


def _read_part_materials(r: TableReader, materials: str) -> dict[str, dict]:
    """[objects.parts.KEY] tables: the material fields given for one part of a mesh file's own
    materials (only with materials = "file"), checked as [objects.material]'s."""
    table = r.table.get("parts")
    if table is None:
        return {}
    if materials != "file":
        r.fail("parts", 'only an object with materials = "file" has parts')
    if not isinstance(table, dict):
        r.fail("parts", f"must be a table of part tables ([objects.parts.NAME]), got {rules.typename(table)}")
    parts = r.sub("parts")
    out = {}
    for key, given in table.items():
        if not isinstance(given, dict):
            parts.fail(key, f"must be a table of material fields, got {rules.typename(given)}")
        material = _read_material(parts.sub(key))
        out[key] = {name: getattr(material, name) for name in MATERIAL_FIELDS if name in given}
    return out


def mesh_field_error(exc: MeshError, file: str | None, field: str) -> SceneError:
    """A mesh's fault as the scene's: naming the scene field too, so the user knows which
    object's mesh failed."""
    detail = exc.message if exc.file in (None, file) else f"{exc.file}: {exc.message}"
    return SceneError(file, field, detail)


def resolve_geometry(obj: SceneObject, base_dir: str, where: str | None = None) -> None:
    """Load ``obj.mesh`` into ``obj.geometry`` (and, with ``materials = "file"``, its parts)."""
    if obj.materials == "file" and not obj.mesh.startswith("builtin:"):
        from .io.materials import load_file_parts  # (and the OBJ/MTL readers) only where a file's materials are used

        obj.geometry, obj.parts = load_file_parts(obj.mesh, base_dir, obj.smooth, where)
    else:
        obj.geometry, obj.parts = load_mesh(obj.mesh, base_dir, obj.smooth, where=where), []


def set_smooth(obj: SceneObject, smooth: bool) -> None:
    """Give ``obj`` smooth (averaged) or flat vertex normals: its mesh is built again, from its
    file (cached readers) or, for a mesh only in memory, from the arrays it was made of."""
    if obj.smooth == smooth and obj.geometry is not None:
        return
    if obj.rebuild is not None:
        obj.geometry, obj.parts = obj.rebuild(smooth)
    else:
        again = SceneObject(mesh=obj.mesh_file or obj.mesh, smooth=smooth, materials=obj.materials)
        resolve_geometry(again, ".")
        obj.geometry, obj.parts = again.geometry, again.parts
    obj.smooth = smooth


def scene_from_dict(data: dict, base_dir: str = ".", file: str | None = None, load_meshes: bool = True) -> Scene:
    """Validate a parsed scene document (the TOML's dict) into a :class:`Scene`.

    ``load_meshes=False`` checks every field but reads no mesh (``geometry`` stays None)."""
    top = TableReader(file, data, "")
    top.check_keys({"render", "camera", "ambient", "eye_attenuation", "lights", "objects", "uniforms"})
    render = _read_render(top.sub("render"))
    camera = _read_camera(top.sub("camera"))
    amb = top.sub("ambient")
    amb.check_keys({"color"})
    ambient = amb.rule("color", Scene.FIELD_RULES["ambient"], 0.05)
    eye_r = top.sub("eye_attenuation")
    eye_r.check_keys({"model", "coefficients"})
    eye_attenuation = _read_attenuation(eye_r, "model", list(EYE_COEFFICIENTS))

    lights_data = data.get("lights", None)
    if lights_data is None:
        lights = [Light()]
    else:
        if not isinstance(lights_data, list):
            top.fail("lights", f"must be an array of tables ([[lights]]), got {rules.typename(lights_data)}")
        if len(lights_data) > MAX_LIGHTS:
            top.fail("lights", f"at most {MAX_LIGHTS} lights are supported, got {len(lights_data)}")
        lights = [_read_light(TableReader(file, t, f"lights[{i}]")) for i, t in enumerate(lights_data)]

    objects_data = data.get("objects")
    if objects_data is None:
        top.fail("objects", "is required: at least one [[objects]] table")
    if not isinstance(objects_data, list) or not objects_data:
        top.fail("objects", "must be a non-empty array of tables ([[objects]])")
    objects = [
        _read_object(TableReader(file, t, f"objects[{i}]"), base_dir, file, load_meshes)
        for i, t in enumerate(objects_data)
    ]
    uniforms = _read_uniforms(top.sub("uniforms"))
    return Scene(
        objects=objects,
        render=render,
        camera=camera,
        ambient=ambient,
        eye_attenuation=eye_attenuation,
        lights=lights,
        uniforms=uniforms,
        path=file,
        implicit_light=lights_data is None,
    )


def load_scene(path, load_meshes: bool = True) -> Scene:
    """Read and validate a TOML scene file; raises :class:`SceneError` on any fault.
    ``load_meshes=False``: every field checked, no mesh read (see :func:`scene_from_dict`)."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise SceneError(path, None, "scene file not found") from None
    except IsADirectoryError:
        raise SceneError(path, None, "is a directory, not a scene file") from None
    except OSError as exc:
        raise SceneError(path, None, f"cannot read scene file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
        data = tomllib.loads(text)
    except UnicodeDecodeError as exc:
        raise SceneError(path, None, f"not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(path, None, f"TOML syntax error: {exc}") from None
    scene = scene_from_dict(data, os.path.dirname(os.path.abspath(path)), path, load_meshes)
    scene.source_text = text
    return scene


def default_scene_path() -> str:
    from .resources import asset_path

    return asset_path("scenes", "default.toml")
