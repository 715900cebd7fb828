"""Building a scene in code: :meth:`Scene.add_mesh`, :meth:`Scene.add_light`, :meth:`Scene.frame`.

Each takes the scene file's fields and reads them with the loader's own readers
(viewer/scene.py), as the table a file would hold at that place (``objects[N]``,
``lights[N]``): the same rules, defaults, normalisation and messages, so a scene built here
and the same scene written as TOML are equal and render bit for bit alike.

    scene = viewer.Scene()
    obj = scene.add_mesh("builtin:torus", kd=[0.8, 0.3, 0.2], shininess=48.0, scale=2.0)
    scene.add_light("point", position=[3, 2, 3], attenuation="physical")
    scene.frame()

They are :class:`~viewer.scene.Scene`'s methods from the moment this module is imported
(``import viewer`` does): they need viewer/inputs.py and the view's fit, which import
viewer/scene.py, so the data layer cannot import them itself without a cycle.
"""

from __future__ import annotations

import os

from ..io.scene_load import _read_light, _read_object
from ..rules import plain
from ..scene import MATERIAL_FIELDS, MAX_LIGHTS, Light, Material, Scene, SceneObject
from ..table_reader import TableReader

OBJECT_FIELDS = ("translate", "rotate", "scale", "smooth", "materials", "material")


def _as_table(value):
    """Code's values (NumPy arrays and scalars, tuples) as the TOML values the readers take."""
    value = plain(value)
    if isinstance(value, dict):
        return {k: _as_table(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_as_table(v) for v in value]
    return value


def _object_table(source_spec: str, fields: dict, where: str) -> dict:
    """The [[objects]] table of ``add_mesh``'s keyword arguments: material fields (ka, kd, ks,
    shininess) given directly go into its [objects.material]."""
    table = {"mesh": source_spec}
    material = fields.pop("material", None)
    if isinstance(material, Material):
        material = {name: getattr(material, name) for name in MATERIAL_FIELDS}
    if material is not None:
        table["material"] = dict(material) if isinstance(material, dict) else material
    for name in MATERIAL_FIELDS:
        if name in fields:
            table.setdefault("material", {})
            if not isinstance(table["material"], dict):
                break  # the reader names the bad material
            table["material"][name] = fields.pop(name)
    table.update(fields)
    return _as_table(table)


def add_mesh(scene: Scene, source, **fields) -> SceneObject:
    """Add ``source`` as the scene's next object and return it (edit it in place).

    ``source``: a mesh path (relative to the working directory), ``"builtin:NAME"``,
    ``(vertices, faces[, normals, colours])`` arrays or a trimesh object. ``fields``: an
    [[objects]] table's (translate, rotate, scale, smooth, materials, material) and the
    material's own (ka, kd, ks, shininess). A path or built-in draws ``material`` (the
    file's default, ``materials="scene"``); arrays and trimesh objects keep what they carry
    (vertex colours, trimesh materials: ``materials="file"``), the material fields given
    overriding it. Raises SceneError naming the field (``objects[N].scale``)."""
    where = f"objects[{len(scene.objects)}]"
    if isinstance(source, (str, os.PathLike)):
        table = _object_table(os.fspath(source), dict(fields), where)
        obj = _read_object(TableReader(None, table, where), os.getcwd(), None)
    else:
        obj = _in_memory_object(source, dict(fields), where)
    scene.objects.append(obj)
    return obj


def _in_memory_object(source, fields: dict, where: str) -> SceneObject:
    """Arrays or a trimesh object (viewer/inputs.py), placed and coloured by ``fields``."""
    from ..inputs import as_mesh_object

    obj = as_mesh_object(source)
    fields.setdefault("materials", "file")
    material = fields.get("material")
    named = set(material) if isinstance(material, dict) else set(MATERIAL_FIELDS) if material is not None else set()
    given = [name for name in MATERIAL_FIELDS if name in fields or name in named]
    table = _object_table("builtin:cube", fields, where)  # read without a mesh: only the fields
    template = _read_object(TableReader(None, table, where), ".", None, load_meshes=False)
    for name in ("translate", "rotate", "scale", "smooth", "materials"):
        setattr(obj, name, getattr(template, name))
    obj.material = template.material
    if obj.materials == "file":
        obj.material_overrides = tuple(given) or None  # the fields given replace what the mesh carries
    return obj


def add_light(scene: Scene, type: str = "point", **fields) -> Light:
    """Add a light and return it: ``type`` "point" or "directional" and a [[lights]] table's
    fields (position or direction, color, intensity, attenuation, coefficients, enabled).
    The scene's default light (a file without [[lights]] has it) goes when the first is added."""
    if scene.implicit_light and scene.lights == [Light()]:
        scene.lights = []
    scene.implicit_light = False
    where = f"lights[{len(scene.lights)}]"
    if len(scene.lights) >= MAX_LIGHTS:
        from ..errors import SceneError

        raise SceneError(None, "lights", f"at most {MAX_LIGHTS} lights are supported")
    light = _read_light(TableReader(None, _as_table({"type": type, **fields}), where))
    scene.lights.append(light)
    return light


def frame(scene: Scene, aspect: float | None = None):
    """Fit ``scene.camera`` to the objects as the viewer's F key does: the same view
    direction, up and field, the eye moved so the objects' bounding sphere fills the
    narrower field (with the viewer's margin); near and far widened to hold it. ``aspect``
    defaults to ``render.size``'s. Returns the new camera."""
    from ..app.camera import OrbitCamera, scene_bounds
    from ..inputs import with_geometry

    with_geometry(scene)
    width, height = scene.render.size
    orbit = OrbitCamera(scene.camera)
    centre, radius = scene_bounds(scene)
    orbit.fit(centre, radius, aspect or width / height)
    scene.camera = orbit.current
    return scene.camera


Scene.add_mesh = add_mesh
Scene.add_light = add_light
Scene.frame = frame
