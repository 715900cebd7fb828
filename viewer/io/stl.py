"""The STL reader (binary and ASCII): a triangle soup, its corners at one position made one vertex."""

from __future__ import annotations

import os
import re

import numpy as np

from ..errors import MeshError
from ..mesh import analysis as mesh_analysis  # its _kernels: the compiled passes or their NumPy twin
from ..mesh.analysis import weld_positions
from .mesh_memory import check_fits

_STL_FACET = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def read_binary_stl(path: str):
    """(positions (3F, 3) float32, faces (F, 3) int32) of a binary STL (a triangle soup;
    the normals are recomputed), or ``None`` for an ASCII STL."""
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        head = f.read(84)
    if len(head) < 84:
        return None
    count = int(np.frombuffer(head, "<u4", 1, 80)[0])
    if size != 84 + count * _STL_FACET.itemsize:
        return None  # ASCII, or not an STL this reader understands
    check_fits(path, 3 * count, count)
    facets = np.fromfile(path, dtype=_STL_FACET, count=count, offset=84)
    positions = np.ascontiguousarray(facets["corners"]).reshape(-1, 3)
    del facets
    return positions, np.arange(3 * count, dtype=np.int32).reshape(-1, 3)


def read_ascii_stl(path: str):
    """(positions (3F, 3) float64 as written, faces (F, 3) int32) of an ASCII STL, every
    solid's facets in order (a triangle soup, like a binary one), or ``None`` for a file not
    starting with ``solid``. Each ``vertex`` (any case) is made a line ``v x y z`` of its own,
    which the OBJ kernels count and parse in C; every other line (facet normals, loops, solid
    names) is skipped, as an OBJ's other statements are."""
    with open(path, "rb") as f:
        text = f.read().lower()
    if not re.match(rb"\s*solid", text):
        return None
    facets = text.count(b"endfacet")
    if not facets:  # (what there is of one): a mesh without faces, refused as such
        return np.empty((0, 3)), np.empty((0, 3), dtype=np.int32)
    check_fits(path, 3 * facets, facets)
    text = text.replace(b"vertex", b"\nv")
    if not text.endswith(b"\n"):
        text += b"\n"  # the C number parsers stop at a newline
    vertices, stray = mesh_analysis._kernels.obj_counts(text)
    if vertices != 3 * facets or stray:
        raise MeshError(path, None, f"ASCII STL has {vertices} vertex lines for {facets} facets; a facet takes three")
    positions = np.empty((vertices, 3), dtype=np.float64)
    if mesh_analysis._kernels.obj_fill(text, positions, np.empty((0, 3), dtype=np.int64)):
        raise MeshError(path, None, "ASCII STL has a vertex line without three numbers")
    return positions, np.arange(vertices, dtype=np.int32).reshape(-1, 3)


def read_stl(path: str):
    """(positions, faces) of a binary or ASCII STL, its corners at equal positions made one
    vertex (:func:`merge_corners`), or ``None`` for a file that is neither."""
    soup = read_binary_stl(path) or read_ascii_stl(path)
    return None if soup is None else merge_corners(soup[0])


def merge_corners(corners: np.ndarray):
    """(positions, faces (F, 3) int32) of a triangle soup's corners (3F, 3), the corners at
    one position made one vertex, the first of them kept: the weld by which build_mesh sums
    smooth normals (viewer/mesh/analysis.py, weld_positions), so the normals, and the image,
    are the soup's; a closed STL keeps about a sixth of its 3F vertices."""
    weld = weld_positions(corners)
    first = weld == np.arange(len(weld), dtype=np.int32)
    number = np.cumsum(first, dtype=np.int32)
    number -= 1
    faces = number[weld].reshape(-1, 3)
    del weld, number
    return corners[first], faces
