"""Materials from mesh files: OBJ + MTL, glTF / GLB, PLY / OFF vertex colours.

A file (or a trimesh object) becomes a list of :class:`FilePart`: triangles with their
texture coordinates, vertex colours and a :class:`~viewer.scene.Material`. The mapping:

- MTL (read here, so values arrive as written): ``Ka Kd Ks Ns`` -> k_a, k_d, k_s, shininess;
  ``map_Kd map_Ks map_Ns`` -> maps that multiply those factors (colour maps sRGB, ``map_Ns``
  linear); each ``usemtl`` group is a part. A statement missing from a material takes
  :class:`Material`'s default.
- glTF metallic-roughness, as a Blinn-Phong lobe of the same width: GGX alpha = roughness^2,
  shininess s = 2/alpha^2 - 2 (at most :data:`MAX_FILE_SHININESS`), k_d = base (1 - metallic),
  k_s = F0 (s + 8)/8 with F0 = 0.04 (1 - metallic) + base metallic (the (s + 8)/8 keeps the
  lobe's energy, on the k_d-is-albedo convention of the lighting equation), k_a = k_d.
  ``baseColorTexture`` -> kd_map; a metallic-roughness texture is not used (the factors are).
- Vertex colours (PLY, OFF, a trimesh with ColorVisuals): sRGB (8-bit c as c/255; a PLY's
  float colours as written), decoded, multiply k_d. PLY and STL are read without trimesh
  (viewer/io/ply.py, viewer/io/stl.py).

Bad material input never stops a mesh from loading: one warning line names the file, and
the documented fallback applies (a default material, a map dropped, UVs set to 0).
"""

from __future__ import annotations

import json
import os
import struct
from dataclasses import dataclass, replace

import numpy as np

from ..errors import MeshError
from ..rules import MAX_SHININESS
from ..surface import Material, Part
from .obj_mtl import MtlMaterial, parse_mtl, read_obj
from .ply import read_ply
from .stl import read_stl
from .textures import COLOUR_MAPS, Texture, image_values, load_texture, srgb_to_linear, texture_from_array, warn

MAX_FILE_SHININESS = 1e4  # glTF roughness 0 would be a mirror (s infinite)
DIELECTRIC_F0 = 0.04


@dataclass
class FilePart:
    """One material's triangles: positions (V, 3), faces (F, 3), uvs (V, 2) or None, colours
    (V, 3) linear or None, and the material (its maps included)."""

    positions: np.ndarray
    faces: np.ndarray
    material: object
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    name: str = ""


def mtl_material(spec: MtlMaterial | None, where: str, has_uvs: bool):
    """A scene Material from a parsed MTL material (its maps loaded; dropped without UVs)."""
    if spec is None:
        return Material()
    material = Material(**spec.values)
    maps = {}
    for name, image in spec.maps.items():
        if not has_uvs:
            warn(
                where,
                f"map_{name.capitalize() if name != 'shininess' else 'Ns'} {os.path.basename(image)} "
                "needs texture coordinates (vt) and the mesh has none; the map is ignored",
            )
            continue
        texture = load_texture(image, name in COLOUR_MAPS, where)
        if texture is not None:
            maps[name] = texture
    return with_maps(material, maps)


def with_maps(material, maps: dict):
    return replace(material, **{f"{name}_map": texture for name, texture in maps.items()})


# --- glTF ---------------------------------------------------------------------------


def gltf_material_factors(path: str) -> tuple[dict[str, dict], int]:
    """The glTF document's materials by name, their factors as written (trimesh keeps the base
    colour factor as 8-bit), and how many materials it has (-1: the document is unreadable here)."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
        if data[:4] == b"glTF":
            length, _ = struct.unpack_from("<I4s", data, 12)
            document = json.loads(data[20 : 20 + length].decode("utf-8"))
        else:
            document = json.loads(data.decode("utf-8"))
        materials = document.get("materials", []) or []
    except Exception:  # trimesh reports an unreadable file
        return {}, -1
    out = {}
    for material in materials:
        if isinstance(material, dict) and isinstance(material.get("name"), str):
            out[material["name"]] = material.get("pbrMetallicRoughness", {}) or {}
    return out, len(materials)


def metallic_roughness_material(base, metallic: float, roughness: float):
    """Blinn-Phong from glTF metallic-roughness (see the module docstring)."""
    base = np.clip(np.asarray(base, dtype=float)[:3], 0.0, None)
    metallic = float(np.clip(metallic, 0.0, 1.0))
    roughness = float(np.clip(roughness, 0.0, 1.0))
    alpha = roughness * roughness
    shininess = MAX_FILE_SHININESS if alpha <= 0.0 else min(2.0 / (alpha * alpha) - 2.0, MAX_FILE_SHININESS)
    f0 = DIELECTRIC_F0 * (1.0 - metallic) + base * metallic
    kd = base * (1.0 - metallic)
    return Material(ka=tuple(kd), kd=tuple(kd), ks=tuple(f0 * (shininess + 8.0) / 8.0), shininess=shininess)


def _pbr_material(visual_material, factors: dict, where: str, has_uvs: bool):
    written = factors.get(getattr(visual_material, "name", None), None)
    if written is not None:
        base = written.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0])
        metallic = written.get("metallicFactor", 1.0)
        roughness = written.get("roughnessFactor", 1.0)
    else:
        base = getattr(visual_material, "baseColorFactor", None)
        base = [1.0, 1.0, 1.0] if base is None else np.asarray(base, float)[:3] / 255.0
        metallic = getattr(visual_material, "metallicFactor", None)
        roughness = getattr(visual_material, "roughnessFactor", None)
        metallic = 1.0 if metallic is None else metallic
        roughness = 1.0 if roughness is None else roughness
    material = metallic_roughness_material(base, metallic, roughness)
    return _with_kd_image(
        material, getattr(visual_material, "baseColorTexture", None), where, has_uvs, "baseColorTexture"
    )


def _with_kd_image(material, image, where: str, has_uvs: bool, what: str):
    """``material`` with the PIL ``image`` (if any, and usable) as its kd_map."""
    texture = None if image is None else _image_texture(image, where, has_uvs, what)
    return material if texture is None else with_maps(material, {"kd": texture})


def _image_texture(image, where: str, has_uvs: bool, what: str) -> Texture | None:
    from .textures import MAX_TEXTURE_SIDE

    if not has_uvs:
        warn(where, f"{what} needs texture coordinates and the mesh has none; the map is ignored")
        return None
    if max(image.size) > MAX_TEXTURE_SIDE:
        warn(where, f"{what} is {image.size[0]}x{image.size[1]}, larger than {MAX_TEXTURE_SIDE} on a side; ignored")
        return None
    try:
        return texture_from_array(image_values(image), True, what)
    except Exception as exc:
        warn(where, f"{what} cannot be decoded ({type(exc).__name__}: {exc}); the map is ignored")
        return None


# --- trimesh objects to parts ----------------------------------------------------------


def _uvs(geometry, where: str) -> np.ndarray | None:
    uv = getattr(geometry.visual, "uv", None)
    if uv is None:
        return None
    uv = np.asarray(uv, dtype=np.float64)
    if uv.ndim != 2 or uv.shape[0] != len(geometry.vertices) or uv.shape[1] < 2:
        warn(where, "texture coordinates do not match the vertices; they are ignored")
        return None
    return _finite_uvs(uv[:, :2].copy(), where)


def _vertex_colors(geometry) -> np.ndarray | None:
    visual = geometry.visual
    if getattr(visual, "kind", None) != "vertex":
        return None
    colours = np.asarray(visual.vertex_colors)
    if colours.ndim != 2 or colours.shape[0] != len(geometry.vertices):
        return None
    return srgb_to_linear(colours[:, :3] / 255.0)


def vertex_colour_material() -> Material:
    """The material of a mesh coloured per vertex: the colours are its k_d (and k_a)."""
    return Material(ka=(1.0, 1.0, 1.0), kd=(1.0, 1.0, 1.0), vertex_colors=True)


def part_from_trimesh(geometry, where: str, mtl: dict | None = None, gltf: dict | None = None) -> FilePart:
    """A FilePart from one trimesh.Trimesh, its material taken from the MTL materials ``mtl``,
    the glTF factors ``gltf``, its own visual, or vertex colours."""
    from trimesh.visual.material import PBRMaterial, SimpleMaterial

    uvs = _uvs(geometry, where)
    colours = _vertex_colors(geometry)
    visual_material = getattr(geometry.visual, "material", None)
    name = getattr(visual_material, "name", None) or ""
    if colours is not None:
        material = vertex_colour_material()
    elif mtl is not None:
        spec = mtl.get(name)
        if spec is None and mtl:
            warn(where, f"material {name!r} is not in the material library; the default material is used")
        material = mtl_material(spec, where, uvs is not None)
    elif isinstance(visual_material, PBRMaterial):
        material = _pbr_material(visual_material, gltf or {}, where, uvs is not None)
    elif isinstance(visual_material, SimpleMaterial):
        material = _simple_material(visual_material, where, uvs is not None)
    else:
        material = Material()
    positions = np.asarray(geometry.vertices, dtype=np.float64)
    faces = np.asarray(geometry.faces, dtype=np.int64).reshape(-1, 3)
    return FilePart(positions, faces, material, uvs, colours, name)


def _simple_material(visual_material, where: str, has_uvs: bool):
    """A trimesh SimpleMaterial built in code: its floats where trimesh kept them, else its 8-bit colours."""
    kwargs = getattr(visual_material, "kwargs", {}) or {}
    values = {}
    for key in ("ka", "kd", "ks"):
        if key in kwargs:
            values[key] = tuple(float(x) for x in np.broadcast_to(np.asarray(kwargs[key], float), (3,)))
    if "kd" not in values and getattr(visual_material, "diffuse", None) is not None:
        values["kd"] = tuple(np.asarray(visual_material.diffuse, float)[:3] / 255.0)
    if "ns" in kwargs:
        values["shininess"] = float(np.clip(float(kwargs["ns"]), 0.0, MAX_SHININESS))
    return _with_kd_image(Material(**values), getattr(visual_material, "image", None), where, has_uvs, "image")


def parts_from_trimesh(loaded, where: str, mtl: dict | None = None, gltf: dict | None = None) -> list[FilePart]:
    """Parts of a trimesh.Trimesh or trimesh.Scene (node transforms applied)."""
    import trimesh

    if isinstance(loaded, trimesh.Scene):
        geometries = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
    elif isinstance(loaded, trimesh.Trimesh):
        geometries = [loaded]
    else:
        geometries = []
    parts = [part_from_trimesh(g, where, mtl, gltf) for g in geometries if len(g.faces)]
    if not parts:
        raise MeshError(where, None, "file holds no triangle mesh")
    return parts


def _read_parts(path: str) -> tuple:
    lower = path.lower()
    if lower.endswith(".obj"):
        return tuple(obj_parts(path))
    if lower.endswith(".ply"):
        ply = read_ply(path, attributes=True)  # as stored (float32 stays float32), without trimesh
        if ply is not None:
            return (ply_part(ply, path),)
    if lower.endswith(".stl"):
        arrays = read_stl(path)  # a triangle soup (welded for smooth normals by build_mesh)
        if arrays is not None:
            return (FilePart(*arrays, Material()),)  # STL holds no materials
    import trimesh  # slow to import: only for the files the direct readers leave to it

    gltf = None
    if lower.endswith((".glb", ".gltf")):
        gltf, count = gltf_material_factors(path)
    try:
        loaded = trimesh.load(path, process=False)
    except Exception as exc:  # trimesh raises many kinds; all mean "cannot read"
        raise MeshError(path, None, f"cannot read mesh: {type(exc).__name__}: {exc}") from None
    parts = parts_from_trimesh(loaded, path, None, gltf)
    if gltf is not None and count == 0:
        # glTF's own default (base 1, metallic 1, roughness 1) is a black rough metal here.
        warn(path, "the glTF file has no materials; the default material is used")
        parts = [replace(p, material=vertex_colour_material() if p.colors is not None else Material()) for p in parts]
    return tuple(parts)


# The sRGB decoding of every 8-bit value c/255: one look-up per channel.
_SRGB_8BIT = srgb_to_linear(np.arange(256) / 255.0)


def ply_part(ply, where: str) -> FilePart:
    """A PLY's one part: its vertex colours (8-bit c as c/255, float as written: sRGB in
    [0, 1], decoded) as a k_d factor of 1, else :class:`Material`'s default; its texture
    coordinates kept (a scene's maps may use them)."""
    uvs = None if ply.uvs is None else _finite_uvs(ply.uvs, where)
    colours = ply.colours
    if colours is not None and colours.dtype == np.uint8:
        colours = _SRGB_8BIT[colours]
    elif colours is not None:
        bad = ~((colours >= 0.0) & (colours <= 1.0))  # NaN too
        if bad.any():
            warn(
                where,
                f"{int(bad.any(axis=1).sum())} vertex colours are outside [0, 1] or not numbers; "
                "they are clamped to [0, 1] (not a number: 0)",
            )
            colours = np.where(np.isnan(colours), 0.0, np.clip(colours, 0.0, 1.0))
        colours = srgb_to_linear(colours)
    material = vertex_colour_material() if colours is not None else Material()
    return FilePart(ply.positions, ply.faces, material, uvs, colours)


def obj_parts(path: str) -> list[FilePart]:
    """An OBJ's ``usemtl`` groups as parts, their materials from its MTL libraries."""
    libraries, groups = read_obj(path)
    mtl: dict[str, MtlMaterial] = {}
    for library in libraries:
        if not os.path.isfile(library):
            warn(path, f"material library {os.path.basename(library)} not found; default materials are used")
            continue
        mtl.update(parse_mtl(library))
    parts = []
    for name, positions, uvs, faces in groups:
        where = path
        if uvs is not None:
            uvs = _finite_uvs(uvs, where)
        spec = mtl.get(name)
        if spec is None and name and mtl:
            warn(path, f"usemtl {name}: no such material in the material library; the default material is used")
        parts.append(FilePart(positions, faces, mtl_material(spec, where, uvs is not None), uvs, None, name))
    if not parts:
        raise MeshError(path, None, "mesh has no triangle faces")
    return parts


def _finite_uvs(uv: np.ndarray, where: str) -> np.ndarray:
    bad = ~np.isfinite(uv)
    if bad.any():
        warn(where, f"{int(bad.any(axis=1).sum())} texture coordinates are NaN or infinite; they are set to (0, 0)")
        uv = np.where(bad, 0.0, uv)
    return uv


# Parts read from files, by (path, mtime, size): a reloaded scene or a file dropped again
# reuses them. Big meshes are not kept, as in viewer/mesh/meshes.py: their arrays would stay
# alive beside every later load (a 4M-face coloured PLY's parts are over 100 MiB: docs/speed.md).
_PARTS_CACHE: dict[tuple, tuple] = {}
PARTS_CACHE_ENTRIES = 16


def read_file_parts(path: str) -> list[FilePart]:
    """The parts of the mesh file at ``path`` (cached by path, modification time and size,
    up to :data:`viewer.mesh.meshes.FILE_CACHE_MAX_FACES` faces)."""
    from ..mesh.meshes import FILE_CACHE_MAX_FACES

    st = os.stat(path)
    key = (path, st.st_mtime_ns, st.st_size)
    parts = _PARTS_CACHE.get(key)
    if parts is None:
        parts = _read_parts(path)
        if sum(len(p.faces) for p in parts) <= FILE_CACHE_MAX_FACES:
            if len(_PARTS_CACHE) >= PARTS_CACHE_ENTRIES:
                _PARTS_CACHE.pop(next(iter(_PARTS_CACHE)))
            _PARTS_CACHE[key] = parts
    return list(parts)


def mesh_parts(parts: list[FilePart], smooth: bool, name: str, where: str):
    """(whole Mesh, [(part Mesh, Material, part name)]): normals are computed on the whole, so
    they stay smooth across part boundaries; each part keeps the vertices its faces use."""
    from ..mesh.meshes import build_mesh, validate_arrays

    offsets = np.cumsum([0] + [len(p.positions) for p in parts])
    positions = np.concatenate([p.positions for p in parts])
    faces = np.concatenate([p.faces + int(o) for p, o in zip(parts, offsets)])  # int32 stays int32
    validate_arrays(positions, faces, where)
    uvs = colors = None
    if any(p.uvs is not None for p in parts):
        uvs = np.concatenate([p.uvs if p.uvs is not None else np.zeros((len(p.positions), 2)) for p in parts])
    if any(p.colors is not None for p in parts):
        colors = np.concatenate([p.colors if p.colors is not None else np.ones((len(p.positions), 3)) for p in parts])
    whole = build_mesh(positions, faces, smooth, name, uvs, colors)
    if len(parts) == 1:  # one material: the part is the whole (no second copy of a big mesh)
        return whole, [(whole, parts[0].material, parts[0].name)]
    stops = np.cumsum([len(p.faces) for p in parts])
    out = []
    for part, start, stop in zip(parts, np.concatenate([[0], stops[:-1]]), stops):
        out.append((_sub_mesh(whole, int(start), int(stop), f"{name}:{part.name}"), part.material, part.name))
    return whole, out


def _sub_mesh(mesh, start: int, stop: int, name: str):
    from ..mesh.meshes import Mesh

    faces = mesh.indices[start:stop]
    used = np.flatnonzero(np.bincount(faces.ravel(), minlength=mesh.vertex_count))
    remap = np.full(mesh.vertex_count, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    pick = lambda a: None if a is None else np.ascontiguousarray(a[used])
    return Mesh(
        mesh.positions[used],
        mesh.normals[used],
        remap[faces],
        name,
        dict(mesh.stats),
        pick(mesh.uvs),
        pick(mesh.colors),
    )


def load_file_parts(spec: str, base_dir: str, smooth: bool, where: str | None = None):
    """(whole Mesh, [Part]) of the mesh file ``spec`` (relative to ``base_dir``), its materials
    taken from the file; the same checks and messages as :func:`viewer.mesh.meshes.load_mesh`."""
    from ..mesh.meshes import check_mesh_path

    path = check_mesh_path(spec, base_dir)
    whole, parts = mesh_parts(read_file_parts(path), smooth, os.path.basename(path), path)
    return whole, [Part(mesh, material, name) for mesh, material, name in parts]
