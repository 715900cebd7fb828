"""Saving a scene whose meshes exist only in memory (``viewer.show(trimesh)``, arrays): each
such mesh is written as a PLY beside the scene file, named after it, and the saved scene names
that file, so the TOML loads and draws what the window drew.

The PLY holds what the reader gives back exactly: positions as doubles, the faces, and vertex
colours as the 8-bit sRGB codes they were decoded from (or, for colours given as floats, as
double sRGB values). Its material goes into the scene as ``[objects.material]`` overrides of
the file's. Before anything is written the PLY is read back through the loader and its mesh
compared with the one in memory (positions, faces, normals; colours as the GPU gets them,
float32); what a PLY cannot hold (several materials, texture maps, normals given by the
caller) is refused with one line, and nothing is written.
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np

from ..errors import OutputError
from ..scene import MATERIAL_FIELDS, Scene
from .atomic import atomic_write
from .textures import srgb_to_linear

_SRGB_CODES = srgb_to_linear(np.arange(256) / 255.0)  # what the PLY reader decodes 8-bit colours to


# The comment in the header of every PLY this module writes: how a re-save knows its own file.
OWN_COMMENT = "written by the Phong viewer (a mesh saved from memory)"


def in_memory(obj) -> bool:
    """Whether ``obj``'s mesh exists only in memory (no file names it)."""
    return obj.rebuild is not None or (obj.mesh.startswith("<") and obj.mesh.endswith(">"))


def memory_name(obj) -> str:
    """A file-name stem for an in-memory mesh: ``<Trimesh>`` -> ``trimesh``."""
    stem = "".join(c for c in obj.mesh.strip("<>").lower() if c.isalnum() or c in "-_")
    return stem or "mesh"


def ply_bytes(positions, faces, colours=None) -> bytes:
    """A binary little-endian PLY: double x y z, then uchar (uint8 ``colours``) or double
    (float ``colours``) red green blue; faces as uchar-counted int lists."""
    positions = np.asarray(positions, np.float64)
    faces = np.asarray(faces, np.int64)
    fields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    colour_type = None
    if colours is not None:
        colour_type = "uchar" if colours.dtype == np.uint8 else "double"
        fields += [(c, "u1" if colour_type == "uchar" else "<f8") for c in ("red", "green", "blue")]
    header = [
        "ply",
        "format binary_little_endian 1.0",
        f"comment {OWN_COMMENT}",
        f"element vertex {len(positions)}",
        "property double x",
        "property double y",
        "property double z",
    ]
    if colour_type:
        header += [f"property {colour_type} {c}" for c in ("red", "green", "blue")]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    vertices = np.empty(len(positions), dtype=fields)
    for k, axis in enumerate("xyz"):
        vertices[axis] = positions[:, k]
    if colour_type:
        for k, channel in enumerate(("red", "green", "blue")):
            vertices[channel] = colours[:, k]
    records = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", 3)])
    records["n"], records["v"] = 3, faces
    return ("\n".join(header) + "\n").encode("ascii") + vertices.tobytes() + records.tobytes()


def _colour_codes(colours: np.ndarray):
    """The 8-bit sRGB codes ``colours`` were decoded from, if every one was; else the double
    sRGB values that decode to them (to float32 rounding)."""
    codes = np.clip(np.searchsorted(_SRGB_CODES, colours), 0, 255).astype(np.uint8)
    if np.array_equal(_SRGB_CODES[codes], colours):
        return codes
    from ..tonemap import srgb_encode

    return np.clip(srgb_encode(colours), 0.0, 1.0)


def _refuse(path: str, why: str):
    raise OutputError(f"{path}: not saved: {why}; write the mesh to a file (e.g. with trimesh's export) and open that")


def _exported_object(obj, ply_path: str, spec: str, where: str):
    """(the object naming ``spec``, the PLY's bytes), checked to load back as drawn."""
    from .materials import load_file_parts

    if obj.materials != "file" or len(obj.parts) > 1:
        _refuse(where, f"its mesh {obj.mesh} has {len(obj.parts)} materials, a PLY holds one")
    geometry = obj.geometry if not obj.parts else obj.parts[0].geometry
    drawn = obj.drawables()[0][1]
    if drawn.maps():
        _refuse(where, f"its mesh {obj.mesh} has texture maps, a PLY holds none")
    colours = geometry.colors if drawn.vertex_colors else None
    data = ply_bytes(geometry.positions, geometry.indices, None if colours is None else _colour_codes(colours))
    # the PLY as the loader will read it: written to a scratch file beside, read, removed
    scratch = ply_path + ".check.ply"
    try:
        atomic_write(scratch, lambda fh: fh.write(data), "a mesh")
        reread, parts = load_file_parts(scratch, ".", obj.smooth, where=scratch)
    finally:
        if os.path.exists(scratch):
            os.unlink(scratch)
    same = (
        np.array_equal(reread.positions, geometry.positions)
        and np.array_equal(reread.indices, geometry.indices)
        and np.array_equal(reread.normals, geometry.normals)
        and (colours is None) == (reread.colors is None)
        and (colours is None or np.array_equal(reread.colors.astype(np.float32), colours.astype(np.float32)))
    )
    if not same:
        _refuse(where, f"its mesh {obj.mesh} (normals given in code, say) would not load back as drawn from a PLY")
    # the PLY's own material, then every field the window drew as an override (k_d stays the
    # file's where vertex colours are k_d: it is the factor 1 they multiply)
    names = tuple(n for n in MATERIAL_FIELDS if not (n == "kd" and drawn.vertex_colors))
    if drawn.vertex_colors and tuple(drawn.kd) != tuple(parts[0].material.kd):
        _refuse(where, f"its mesh {obj.mesh} has vertex colours times a k_d factor, a PLY holds the colours alone")
    material = replace(obj.material, **{n: getattr(drawn, n) for n in names})
    saved = replace(
        obj,
        mesh=spec,
        mesh_file=os.path.abspath(ply_path),
        material=material,
        material_overrides=names,
        part_materials={},
        rebuild=None,
    )
    return saved, data


def with_meshes_as_files(scene: Scene, toml_path: str) -> tuple[Scene, list[tuple[str, bytes]]]:
    """``scene`` with each in-memory mesh named as a PLY beside ``toml_path`` (SCENE.ply,
    SCENE-2.ply ...), and [(path, bytes)] of the PLYs to write; raises OutputError (one line)
    for a mesh a PLY cannot hold."""
    stem = os.path.splitext(os.path.abspath(toml_path))[0]
    objects, files = list(scene.objects), []
    number = 1
    for k, obj in enumerate(objects):
        if not in_memory(obj) or obj.geometry is None:
            continue
        # a PLY of the user's own by that name is never overwritten: the next free name is taken
        while not _free_for_us(ply_path := stem + (f"-{number}" if number > 1 else "") + ".ply"):
            number += 1
        number += 1
        objects[k], data = _exported_object(obj, ply_path, os.path.basename(ply_path), toml_path)
        files.append((ply_path, data))
    return (replace(scene, objects=objects) if files else scene), files


def _free_for_us(path: str) -> bool:
    """Whether a mesh saved from memory may be written at ``path``: no file there, or a PLY this
    module wrote (its header's comment says so; a re-save replaces its own file)."""
    if not os.path.exists(path):
        return True
    try:
        with open(path, "rb") as fh:
            head = fh.read(512)
    except OSError:
        return False
    return head.startswith(b"ply") and OWN_COMMENT.encode() in head.split(b"end_header")[0]


def write_files(files: list[tuple[str, bytes]]) -> list[str]:
    """Write each (path, bytes) atomically; returns the paths that did not exist before (so a
    save that fails after them can remove them)."""
    created = []
    for path, data in files:
        existed = os.path.exists(path)
        atomic_write(path, lambda fh, data=data: fh.write(data), "a mesh")
        if not existed:
            created.append(path)
    return created
