"""Direct readers: a PLY, STL or OBJ file's geometry read into arrays without trimesh, each
format by its own module (viewer/io/ply.py, viewer/io/stl.py; the OBJ's v/f lines here, by
two C passes), with the memory a load needs checked first (viewer/io/mesh_memory.py).

Anything these readers do not recognise returns ``None`` and is read through trimesh by
:mod:`viewer.mesh.meshes` and :mod:`viewer.io.materials`.
"""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..mesh import analysis as mesh_analysis  # its _kernels: the compiled passes or their NumPy twin
from .mesh_memory import check_fits
from .ply import read_ply
from .stl import read_stl


def read_obj_geometry(path: str):
    """(positions (V, 3) float64, faces (T, 3) int64) of an OBJ file's ``v`` and ``f``
    statements, polygons as fans, in two C passes over its text (count, then fill): the
    geometry a plain ``mesh = "x.obj"`` draws (vt, vn, usemtl and groups are skipped; a
    mesh's own materials are read by viewer/io/obj_mtl.py). Numbers as written, in float64."""
    with open(path, "rb") as f:
        text = f.read()
    if not text.endswith(b"\n"):
        text += b"\n"  # every line ends in a newline: the C number parsers stop there
    vertices, triangles = mesh_analysis._kernels.obj_counts(text)
    check_fits(path, vertices, triangles)
    positions = np.empty((vertices, 3), dtype=np.float64)
    faces = np.empty((triangles, 3), dtype=np.int64)
    bad_line = mesh_analysis._kernels.obj_fill(text, positions, faces)
    if bad_line:
        raise MeshError(
            path,
            None,
            f"cannot read mesh (line {bad_line}): a v line takes three numbers, "
            "an f line vertex numbers (from 1, or negative from the last)",
        )
    return positions, faces


def read_direct(path: str):
    """(positions, faces) of a PLY, STL or OBJ through the direct readers, else ``None``."""
    lower = path.lower()
    if lower.endswith(".ply"):
        mesh = read_ply(path)
        return None if mesh is None else (mesh.positions, mesh.faces)
    if lower.endswith(".stl"):
        return read_stl(path)
    if lower.endswith(".obj"):
        return read_obj_geometry(path)
    return None
