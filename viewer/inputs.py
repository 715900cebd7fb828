"""What ``viewer.render(x)``, ``HeadlessRenderer.render(x)`` and ``viewer.show(x)`` accept.

:func:`as_scene` turns any of these into a validated :class:`~viewer.scene.Scene`:

- a Scene (returned as it is);
- a scene path (``.toml``);
- a mesh path (``.obj .ply .stl .off .glb .gltf``), drawn with the file's own materials;
- ``"builtin:NAME"``, a built-in mesh with the default material;
- a ``trimesh.Trimesh`` or ``trimesh.Scene`` (node transforms applied), with its materials;
- arrays ``(vertices, faces)`` or ``(vertices, faces, normals)`` or ``(vertices, faces,
  normals, colours)``; normals may be None (then smooth normals are computed); colours are
  per vertex, floats in [0, 1] taken as linear k_d, or 8-bit integers taken as sRGB.

A bare mesh gets :func:`framing_camera` (the whole mesh in view from the front, a little
above and to the right) and :data:`DEFAULT_LIGHT_RIG`, and the Scene's other defaults.
"""

from __future__ import annotations

import copy
import math
import os

import numpy as np

from .errors import MeshError, SceneError
from .io.scene_load import load_scene
from .mesh import analysis as mesh_analysis
from .scene import MATERIAL_FIELDS, Camera, Light, Material, Part, Scene, SceneObject

# Directional lights (so the rig does not depend on the mesh's size): a key light from the
# upper right front, a dimmer fill from the left and a rim light from behind.
DEFAULT_LIGHT_RIG = (
    Light("directional", direction=(-1.0, -1.0, -1.0), color=(1.0, 1.0, 1.0), intensity=0.9),
    Light("directional", direction=(1.0, -0.3, -0.6), color=(1.0, 1.0, 1.0), intensity=0.35),
    Light("directional", direction=(0.0, -0.5, 1.0), color=(1.0, 1.0, 1.0), intensity=0.25),
)
# A mesh whose file gives it no material (an STL, a plain PLY, a trimesh without colours):
# a mid-tone blue grey, so the rig's lights leave it well short of white (k_d times the key
# and fill, about 0.6) and the white labels over it stay legible.
BARE_MESH_MATERIAL = Material(ka=(0.42, 0.48, 0.58), kd=(0.42, 0.48, 0.58), ks=(0.25, 0.25, 0.25), shininess=40.0)
FRAMING_DIRECTION = (0.35, 0.3, 1.0)  # from the mesh's centre towards the eye
FRAMING_MARGIN = 1.15  # the bounding sphere fills 1/1.15 of the narrower field


def as_scene(x, size=None) -> Scene:
    """A :class:`Scene` for any accepted input (see the module docstring); ``size`` sets
    ``render.size`` of a scene made for a bare mesh (its camera is framed for that aspect)."""
    if isinstance(x, Scene):
        return with_geometry(x)
    if isinstance(x, (str, os.PathLike)):
        path = os.fspath(x)
        if path.lower().endswith(".toml"):
            return load_scene(path)
        if path.startswith("builtin:"):  # a built-in mesh, drawn with the default material
            return mesh_scene(with_geometry(Scene([SceneObject(path)])).objects[0], size)
        from .io.materials import load_file_parts

        geometry, parts = load_file_parts(os.path.abspath(path), ".", True, where=path)
        return mesh_scene(SceneObject(mesh=path, geometry=geometry, materials="file", parts=parts), size)
    return mesh_scene(as_mesh_object(x), size)


def as_mesh_object(x) -> SceneObject:
    """The object of a trimesh object or (vertices, faces[, normals, colours]) arrays, its
    geometry built and its materials (trimesh's, vertex colours) its parts."""
    kind = type(x).__module__.split(".")[0]
    if kind == "trimesh":
        return _trimesh_object(x)
    if isinstance(x, (tuple, list)) and 2 <= len(x) <= 4:
        return _array_object(*x)
    raise SceneError(
        None,
        None,
        f"cannot show or render a {type(x).__name__}: give a Scene, a scene or mesh "
        "path, a trimesh.Trimesh or trimesh.Scene, or (vertices, faces[, normals, colours]) arrays",
    )


def with_geometry(scene: Scene) -> Scene:
    """``scene`` with the mesh of every object built in code without one loaded (``mesh``
    relative to the scene file's folder, or the working directory)."""
    from .io.scene_meshes import resolve_geometry

    if not scene.objects:
        raise SceneError(scene.path, "objects", "is required: at least one object (scene.add_mesh(...))")
    base = os.path.dirname(os.path.abspath(scene.path)) if scene.path else "."
    for obj in scene.objects:
        if obj.geometry is None:
            resolve_geometry(obj, base, where=scene.path)
    return scene


def _trimesh_object(mesh) -> SceneObject:
    from .io.materials import mesh_parts, parts_from_trimesh

    where = f"<{type(mesh).__name__}>"
    file_parts = parts_from_trimesh(mesh, where)

    def rebuild(smooth: bool):
        geometry, parts = mesh_parts(file_parts, smooth, where, where)
        return geometry, [Part(m, material, name) for m, material, name in parts]

    geometry, parts = rebuild(True)
    return SceneObject(mesh=where, geometry=geometry, materials="file", parts=parts, rebuild=rebuild)


def _array_object(vertices, faces, normals=None, colours=None) -> SceneObject:
    from .io.textures import srgb_to_linear
    from .mesh.meshes import Mesh, build_mesh, validate_arrays

    where = "<arrays>"
    try:
        positions = np.asarray(vertices, dtype=np.float64)
        indices = np.asarray(faces)
        if indices.dtype.kind not in "iu":
            raise MeshError(where, "faces", f"must be integer vertex indices, got {indices.dtype}")
        indices = indices.astype(np.int64)
    except (TypeError, ValueError) as exc:
        raise MeshError(where, None, f"vertices and faces must be numeric arrays ({exc})") from None
    validate_arrays(positions, indices, where)
    colors = None
    if colours is not None:
        raw = np.asarray(colours)
        if raw.ndim != 2 or raw.shape[0] != len(positions) or raw.shape[1] not in (3, 4):
            raise MeshError(where, "colours", f"must be (V, 3) or (V, 4) per vertex, got shape {raw.shape}")
        if raw.dtype.kind in "iu":
            colors = srgb_to_linear(np.clip(raw[:, :3], 0, 255) / 255.0)
        else:
            colors = np.asarray(raw[:, :3], dtype=np.float64)
            if not np.isfinite(colors).all() or colors.min() < 0.0:
                raise MeshError(where, "colours", "must be finite and >= 0")
    mesh = build_mesh(positions, indices, True, where, None, colors)
    if normals is not None:
        n = np.asarray(normals, dtype=np.float64)
        if n.shape != positions.shape or not np.isfinite(n).all():
            raise MeshError(where, "normals", f"must be finite (V, 3) like the vertices, got shape {n.shape}")
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(length > 1e-12, n / np.where(length > 1e-12, length, 1.0), mesh.normals)
        mesh = Mesh(mesh.positions, n, mesh.indices, where, mesh.stats, None, colors)
    material = Material(kd=(1.0, 1.0, 1.0), vertex_colors=True) if colors is not None else Material()
    given = mesh

    def rebuild(smooth: bool):  # smooth: the normals given (or computed); flat: the faces'
        built = given if smooth else build_mesh(positions, indices, False, where, None, colors)
        return built, [Part(built, material, "")]

    return SceneObject(mesh=where, geometry=mesh, materials="file", parts=[Part(mesh, material, "")], rebuild=rebuild)


def mesh_scene(obj: SceneObject, size=None) -> Scene:
    """A scene of one mesh with a framing camera and the default light rig; a mesh without a
    material of its own gets BARE_MESH_MATERIAL (as [objects.material] overrides, so a saved
    scene draws it alike)."""
    if obj.materials == "file" and obj.parts and all(p.material == Material() for p in obj.parts):
        obj.material = copy.deepcopy(BARE_MESH_MATERIAL)
        obj.material_overrides = MATERIAL_FIELDS
    scene = Scene(objects=[obj], lights=copy.deepcopy(list(DEFAULT_LIGHT_RIG)))
    if size is not None:
        scene.render.size = (int(size[0]), int(size[1]))
    width, height = scene.render.size
    scene.camera = framing_camera(obj.geometry, width / height)
    return scene


def framing_camera(geometry, aspect: float, fov_y: float = 40.0) -> Camera:
    """A camera looking at the bounding box's centre c (r: the farthest vertex from it) from c + d w, w the unit
    FRAMING_DIRECTION, d = FRAMING_MARGIN r / sin(min(fov_y, fov_x)/2); near and far bracket the sphere.
    ``geometry``: a Mesh (its cached bounds are used) or (V, 3) positions; float64 arithmetic either way."""
    positions = getattr(geometry, "positions", geometry)
    lo, hi = geometry.bounds if hasattr(geometry, "bounds") else mesh_analysis.bounds(positions)
    centre = (lo + hi) / 2.0
    radius = max(_reach(positions, centre), 1e-6 * max(1.0, float(np.abs(centre).max())))
    half_y = math.radians(fov_y) / 2.0
    half_x = math.atan(math.tan(half_y) * aspect)
    distance = FRAMING_MARGIN * radius / math.sin(min(half_y, half_x))
    w = np.asarray(FRAMING_DIRECTION) / np.linalg.norm(FRAMING_DIRECTION)
    eye = centre + distance * w
    return Camera(
        eye=tuple(float(v) for v in eye),
        target=tuple(float(v) for v in centre),
        up=(0.0, 1.0, 0.0),
        fov_y=fov_y,
        near=(distance - radius) * 0.5,
        far=(distance + radius) * 2.0,
    )


# Vertices measured per step by _reach: its float64 temporaries stay this many rows.
REACH_STEP_ROWS = 1 << 16


def _reach(positions: np.ndarray, centre: np.ndarray) -> float:
    """max_v |p_v - c| in float64, in steps of REACH_STEP_ROWS vertices (no (V, 3) temporary)."""
    farthest = 0.0
    for start in range(0, len(positions), REACH_STEP_ROWS):
        offsets = positions[start : start + REACH_STEP_ROWS] - centre
        farthest = max(farthest, float((offsets * offsets).sum(axis=1).max()))
    return math.sqrt(farthest)
