"""Reading a scene file: the TOML's dict, section by section, into the scene classes
(viewer/scene.py), and the file-level checks (unreadable, not UTF-8, not TOML).

A scene either loads completely or raises :class:`SceneError` naming the file
and the field; nothing is half-loaded. Loading is plain TOML and data only:
no code in a scene file is ever run.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import fields

import numpy as np

from .. import rules
from ..errors import MeshError, SceneError
from ..mesh.meshes import resolve_mesh_path
from ..scene import (
    EYE_COEFFICIENTS,
    MATERIAL_FIELDS,
    MAX_LIGHTS,
    POINT_COEFFICIENTS,
    Attenuation,
    Camera,
    Light,
    RenderSettings,
    Scene,
    SceneObject,
)
from ..surface import Material, part_keys
from ..table_reader import TableReader
from .scene_meshes import mesh_field_error, resolve_geometry
from .textures import WARNING_CONTEXT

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
    from ..resources import asset_path

    return asset_path("scenes", "default.toml")
