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

import numpy as np

from . import rules, transforms
from .errors import MeshError, SceneError
from .mesh.meshes import Mesh, load_mesh, resolve_mesh_path
from .surface import Material, Part, part_keys
from .table_reader import TableReader
from .io.textures import WARNING_CONTEXT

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


@dataclass
class RenderSettings:
    size: tuple[int, int] = (640, 480)
    specular: str = "blinn"
    shading: str = "fragment"
    background: RGB = (0.0, 0.0, 0.0)
    samples: int = 1  # MSAA samples per pixel (1 = off)


@dataclass
class Camera:
    eye: tuple[float, float, float] = (0.0, 0.0, 4.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 40.0
    near: float = 0.1
    far: float = 100.0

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
class Attenuation:
    """F_att(d): none = 1; physical = 1/d^2; plausible = 1/(F0 + F1 d + F2 d^2)."""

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


@dataclass
class Light:
    type: str = "point"
    position: tuple[float, float, float] = (3.0, 3.0, 3.0)
    direction: tuple[float, float, float] = (-1.0, -1.0, -1.0)  # the way the light travels
    color: RGB = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    attenuation: Attenuation = field(default_factory=Attenuation)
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


@dataclass
class SceneObject:
    """One mesh in the scene. Built in code, ``SceneObject("builtin:sphere")`` is a unit sphere
    at the origin with the default Material; its geometry loads on first render (or give
    ``geometry``). ``materials="file"`` draws the mesh file's own materials (``parts``)."""

    mesh: str
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    smooth: bool = True
    material: Material = field(default_factory=Material)
    geometry: Mesh | None = field(default=None, compare=False)  # resolved by load_scene
    materials: str = "scene"      # "scene": ``material`` alone; "file": the parts' own (MATERIAL_SOURCES)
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
            self.part_materials = {key: {f: v for f, v in own.items() if f != name}
                                   for key, own in self.part_materials.items() if set(own) - {name}}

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
        return ((self.mesh_file or self.mesh, self._drawn_material(), *_compared(self, ("mesh", "material")))
                == (other.mesh_file or other.mesh, other._drawn_material(), *_compared(other, ("mesh", "material"))))

    def _drawn_material(self):
        """What of ``material`` is drawn: all of it, or with the file's materials only the
        fields that override them (the others are not used, and a scene file cannot hold them)."""
        if self.materials == "file":
            return tuple(getattr(self.material, name) for name in self.material_overrides or ())
        return self.material


@dataclass
class Scene:
    """A whole scene. ``Scene([SceneObject("builtin:cube")])`` renders with the defaults of each
    part: RenderSettings (640x480, Blinn, per fragment), Camera (eye (0, 0, 4) looking at the
    origin), ambient 0.05 and one white point light at (3, 3, 3)."""

    objects: list[SceneObject]
    render: RenderSettings = field(default_factory=RenderSettings)
    camera: Camera = field(default_factory=Camera)
    ambient: RGB = (0.05, 0.05, 0.05)
    eye_attenuation: Attenuation = field(default_factory=Attenuation)
    lights: list[Light] = field(default_factory=lambda: [Light()])
    # Where the scene came from: not part of what it is (equality ignores them).
    path: str | None = field(default=None, compare=False)
    source_text: str | None = field(default=None, compare=False, repr=False)  # the TOML as read

    def copy(self) -> "Scene":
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


def _read_attenuation(r: TableReader, model_key: str, default_coefficients) -> Attenuation:
    model = r.choice(model_key, "none", ATTENUATION_MODELS)
    coefficients = r.rule("coefficients", rules.coefficients, default_coefficients, model)
    return Attenuation(model, coefficients)


def _read_render(r: TableReader) -> RenderSettings:
    r.check_keys({"size", "specular", "shading", "background", "samples"})
    size = r.table.get("size", [640, 480])
    if (not isinstance(size, (list, tuple)) or len(size) != 2
            or any(isinstance(s, bool) or not isinstance(s, int) for s in size)):
        r.fail("size", f"must be [width, height] in whole pixels, got {rules.describe(size)}")
    if not all(1 <= s <= MAX_IMAGE_SIZE for s in size):
        r.fail("size", f"each side must be between 1 and {MAX_IMAGE_SIZE}, got {list(size)}")
    return RenderSettings(
        size=(int(size[0]), int(size[1])),
        specular=r.choice("specular", "blinn", SPECULAR_MODELS),
        shading=r.choice("shading", "fragment", SHADING_MODES),
        background=r.color("background", 0.0),
        samples=r.integer("samples", 1, allowed=MSAA_SAMPLES),
    )


def _read_camera(r: TableReader) -> Camera:
    r.check_keys({"eye", "target", "up", "fov_y", "near", "far"})
    cam = Camera(
        eye=r.vector("eye", [0.0, 0.0, 4.0]),
        target=r.vector("target", [0.0, 0.0, 0.0]),
        up=r.vector("up", [0.0, 1.0, 0.0], nonzero=True),
        fov_y=r.number("fov_y", 40.0, exclusive_min=0.0, maximum=179.0),
        near=r.number("near", 0.1, exclusive_min=0.0),
        far=r.number("far", 100.0, exclusive_min=0.0),
    )
    if cam.far <= cam.near:
        r.fail("far", f"must be greater than near ({cam.near:g}), got {cam.far:g}")
    problem = camera_orientation_problem(cam.eye, cam.target, cam.up)
    if problem:
        r.fail(problem[0].split(".")[-1], problem[1])
    return cam


def validate_camera(camera: Camera) -> Camera:
    """``camera`` checked by the rules of a scene file's [camera] (a :class:`SceneError`
    names the field, e.g. ``camera.far``); returns it as the loader would read it."""
    table = {f.name: list(getattr(camera, f.name)) if isinstance(getattr(camera, f.name), (tuple, list, np.ndarray))
             else getattr(camera, f.name) for f in fields(camera)}
    return _read_camera(TableReader(None, table, "camera"))


def _read_light(r: TableReader) -> Light:
    kind = r.choice("type", "point", LIGHT_TYPES)
    common = {"type", "color", "intensity", "enabled"}
    if kind == "point":
        r.check_keys(common | {"position", "attenuation", "coefficients"})
        attenuation = _read_attenuation(r, "attenuation", [1.0, 0.09, 0.032])
        return Light("point", position=r.vector("position", [3.0, 3.0, 3.0]),
                     color=r.color("color", 1.0), intensity=r.rule("intensity", rules.intensity, 1.0),
                     attenuation=attenuation, enabled=r.boolean("enabled", True))
    r.check_keys(common | {"direction"})
    if "direction" not in r.table:
        r.fail("direction", "is required for a directional light")
    return Light("directional", direction=r.rule("direction", rules.direction, None),
                 color=r.color("color", 1.0), intensity=r.rule("intensity", rules.intensity, 1.0),
                 enabled=r.boolean("enabled", True))


def _read_material(r: TableReader) -> Material:
    r.check_keys({"ka", "kd", "ks", "shininess"})
    return Material(ka=r.color("ka", 1.0), kd=r.color("kd", 0.8), ks=r.color("ks", 0.5),
                    shininess=r.rule("shininess", rules.shininess, 32.0))


def _read_object(r: TableReader, base_dir: str, file: str | None, load_meshes: bool = True) -> SceneObject:
    r.check_keys({"mesh", "translate", "rotate", "scale", "smooth", "material", "materials", "parts"})
    mesh_spec = r.string("mesh")
    scale = r.table.get("scale", 1.0)
    if isinstance(scale, (int, float)) and not isinstance(scale, bool):
        s = r.number("scale", 1.0)
        scale = (s, s, s)
    else:
        scale = r.vector("scale", scale)
    if any(abs(s) < 1e-30 for s in scale):
        r.fail("scale", "must be non-zero on every axis (a flat object has no normal matrix)")
    obj = SceneObject(mesh=mesh_spec, translate=r.vector("translate", [0.0, 0.0, 0.0]),
                      rotate=r.vector("rotate", [0.0, 0.0, 0.0]), scale=scale,
                      smooth=r.boolean("smooth", True), material=_read_material(r.sub("material")),
                      materials=r.choice("materials", "scene", MATERIAL_SOURCES))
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
    top.check_keys({"render", "camera", "ambient", "eye_attenuation", "lights", "objects"})
    render = _read_render(top.sub("render"))
    camera = _read_camera(top.sub("camera"))
    amb = top.sub("ambient")
    amb.check_keys({"color"})
    ambient = amb.color("color", 0.05)
    eye_r = top.sub("eye_attenuation")
    eye_r.check_keys({"model", "coefficients"})
    eye_attenuation = _read_attenuation(eye_r, "model", [1.0, 0.0, 0.01])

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
    objects = [_read_object(TableReader(file, t, f"objects[{i}]"), base_dir, file, load_meshes)
               for i, t in enumerate(objects_data)]
    return Scene(objects=objects, render=render, camera=camera, ambient=ambient,
                 eye_attenuation=eye_attenuation, lights=lights, path=file)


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
