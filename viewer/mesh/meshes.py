"""Triangle meshes: the built-ins, files (binary PLY and STL read directly, others through
trimesh), and normals.

A :class:`Mesh` is plain data (positions, per-vertex normals, triangle indices; float64, or
float32 as a file stored them) that both renderers consume. trimesh is imported only when a
mesh file other than binary PLY or STL is read, so start-up stays fast.
A mesh is refused only when it would not fit in memory (:func:`check_fits`).
"""

from __future__ import annotations

import math
import os
import re
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from ..errors import MeshError
from ..io.mesh_memory import check_fits
from ..io.mesh_readers import read_direct
from . import analysis as mesh_analysis
from .analysis import weld_positions

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")

# Normals shorter than this (after area-weighted averaging) are "degenerate":
# a thin sheet whose faces cancel, or a vertex used only by zero-area faces.
DEGENERATE_NORMAL_LENGTH = 1e-12


# Where a load reports its progress: progress(stage, fraction) with the stage "reading" or
# "normals"; set per thread by :func:`reporting_progress` (a viewer's loading thread), so
# load_scene and load_mesh need no extra parameter.
_PROGRESS: ContextVar = ContextVar("mesh_load_progress", default=None)


@contextmanager
def reporting_progress(progress):
    """Mesh loads in this thread (and context) call ``progress(stage, fraction)`` meanwhile."""
    token = _PROGRESS.set(progress)
    try:
        yield
    finally:
        _PROGRESS.reset(token)


def _report(stage: str, fraction: float) -> None:
    progress = _PROGRESS.get()
    if progress is not None:
        progress(stage, fraction)


@dataclass(frozen=True, eq=False)
class Mesh:
    """Indexed triangles. ``positions`` and ``normals`` (V, 3) float64, ``indices`` (F, 3) int64;
    optional per-vertex ``uvs`` (V, 2) texture coordinates (v up) and ``colors`` (V, 3) linear
    vertex colours (a factor of k_d where the material says so). A mesh file stored in float32
    keeps float32 positions and normals (its exact values, half the memory) and int32 indices.
    Normals are computed in float64 either way."""

    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    name: str = ""
    stats: dict = field(default_factory=dict)
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    # Per vertex the smallest index at the same position (weld_positions), kept from the
    # normals for the analyses.
    weld: np.ndarray | None = field(default=None, repr=False)

    @property
    def face_count(self) -> int:
        return int(self.indices.shape[0])

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) of the positions per axis, float64 (one pass in C)."""
        return mesh_analysis.bounds(self.positions)

    @cached_property
    def center(self) -> np.ndarray:
        """The centre of the bounding box: where both renderers put the origin of the mesh's
        positions and of the coordinates it is lit in, so float32 keeps them exact."""
        lo, hi = self.bounds
        return (lo + hi) / 2.0

    @cached_property
    def closed(self) -> bool:
        """:func:`viewer.mesh.analysis.encloses_volume` of this mesh: whether a renderer may
        cull its back faces. Computed once, when first asked."""
        return mesh_analysis.encloses_volume(self.positions, self.indices, self.weld, self.bounds)


def face_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Unnormalised face normals (p1 - p0) x (p2 - p0) in float64; length = twice the area."""
    p0 = positions[indices[:, 0]]
    e1 = np.subtract(positions[indices[:, 1]], p0, dtype=np.float64)
    e2 = np.subtract(positions[indices[:, 2]], p0, dtype=np.float64)
    return np.cross(e1, e2)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = length > DEGENERATE_NORMAL_LENGTH
    return np.where(ok, v / np.where(ok, length, 1.0), fallback)


def build_mesh(positions, indices, smooth: bool = True, name: str = "", uvs=None, colors=None, progress=None) -> Mesh:
    """Vertex normals for a triangle soup.

    smooth: n_v = normalize(sum over faces at p_v of (p1-p0)x(p2-p0)), area-weighted,
    accumulated over vertices at the same position (so UV seams stay smooth).
    A vertex whose sum vanishes takes the unit normal of one of its faces.
    flat: every face gets its own three vertices with the face's unit normal.
    ``uvs`` and ``colors`` (per vertex, optional) follow their vertices.
    ``progress(fraction)``, if given, is called as the faces are worked through.
    """
    positions = np.asarray(positions)
    positions = np.ascontiguousarray(positions, dtype=np.float32 if positions.dtype == np.float32 else np.float64)
    indices = np.asarray(indices)
    # int32 ids stay as they are; uint32 ones only if they all fit (one pass over them)
    narrow = indices.dtype == np.int32 or (
        indices.dtype == np.uint32 and (indices.size == 0 or int(indices.max()) < 2**31)
    )
    indices = indices.view(np.int32) if narrow and indices.dtype == np.uint32 else indices
    indices = np.ascontiguousarray(indices, dtype=np.int32 if narrow else np.int64)
    up = np.array([0.0, 0.0, 1.0])
    if not smooth:
        fn = face_normals(positions, indices)
        degenerate_faces = int(np.count_nonzero(np.linalg.norm(fn, axis=1) <= DEGENERATE_NORMAL_LENGTH))
        flat_positions = positions[indices].reshape(-1, 3)
        flat_normals = np.repeat(_unit(fn, up), 3, axis=0).astype(positions.dtype, copy=False)
        flat_indices = np.arange(flat_positions.shape[0], dtype=indices.dtype).reshape(-1, 3)
        return Mesh(
            flat_positions,
            flat_normals,
            flat_indices,
            name,
            {"degenerate_faces": degenerate_faces, "degenerate_normals": 0},
            *(None if a is None else np.asarray(a, np.float64)[indices].reshape(-1, a.shape[1]) for a in (uvs, colors)),
        )
    weld = weld_positions(positions)
    vertex_normals, degenerate_faces, degenerate = mesh_analysis.vertex_normals(
        positions, indices, weld, DEGENERATE_NORMAL_LENGTH, progress
    )
    return Mesh(
        positions,
        vertex_normals,
        indices,
        name,
        {"degenerate_faces": degenerate_faces, "degenerate_normals": degenerate},
        *(None if a is None else np.ascontiguousarray(a, np.float64) for a in (uvs, colors)),
        weld=weld,
    )


# --- built-in meshes -------------------------------------------------------------


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: 20 * 4**subdivisions faces."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [
        (-1, t, 0),
        (1, t, 0),
        (-1, -t, 0),
        (1, -t, 0),
        (0, -1, t),
        (0, 1, t),
        (0, -1, -t),
        (0, 1, -t),
        (t, 0, -1),
        (t, 0, 1),
        (-t, 0, -1),
        (-t, 0, 1),
    ]
    faces = np.array(
        [
            (0, 11, 5),
            (0, 5, 1),
            (0, 1, 7),
            (0, 7, 10),
            (0, 10, 11),
            (1, 5, 9),
            (5, 11, 4),
            (11, 10, 2),
            (10, 7, 6),
            (7, 1, 8),
            (3, 9, 4),
            (3, 4, 2),
            (3, 2, 6),
            (3, 6, 8),
            (3, 8, 9),
            (4, 9, 5),
            (2, 4, 11),
            (6, 2, 10),
            (8, 6, 7),
            (9, 8, 1),
        ],
        dtype=np.int64,
    )
    v = np.array(verts, dtype=float)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
        unique_edges, edge_index = np.unique(edges, axis=0, return_inverse=True)
        edge_index = edge_index.reshape(3, -1)
        mid = v[unique_edges[:, 0]] + v[unique_edges[:, 1]]
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        m01, m12, m20 = (edge_index[k] + len(v) for k in range(3))
        a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
        faces = np.concatenate(
            [np.stack(f, axis=1) for f in ((a, m01, m20), (b, m12, m01), (c, m20, m12), (m01, m12, m20))]
        )
        v = np.concatenate([v, mid])
    return v, faces


def uv_sphere(stacks: int, slices: int) -> tuple[np.ndarray, np.ndarray]:
    theta = np.linspace(0, math.pi, stacks + 1)
    phi = np.linspace(0, 2 * math.pi, slices + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(th) * np.cos(ph), np.cos(th), -np.sin(th) * np.sin(ph)], axis=-1).reshape(-1, 3)
    idx = np.arange((stacks + 1) * (slices + 1)).reshape(stacks + 1, slices + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    p = v[faces]
    keep = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) > 1e-12  # pole slivers
    return v, faces[keep]


def cube() -> tuple[np.ndarray, np.ndarray]:
    """Cube [-1, 1]^3, 12 faces, CCW seen from outside."""
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    faces = np.array(
        [
            (0, 1, 3),
            (0, 3, 2),
            (4, 6, 7),
            (4, 7, 5),
            (0, 4, 5),
            (0, 5, 1),
            (2, 3, 7),
            (2, 7, 6),
            (0, 2, 6),
            (0, 6, 4),
            (1, 5, 7),
            (1, 7, 3),
        ],
        dtype=np.int64,
    )
    return v, faces


def torus(major: float = 1.0, minor: float = 0.35, rings: int = 64, sides: int = 32):
    u = np.linspace(0, 2 * math.pi, rings, endpoint=False)
    w = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    uu, ww = np.meshgrid(u, w, indexing="ij")
    r = major + minor * np.cos(ww)
    v = np.stack([r * np.cos(uu), minor * np.sin(ww), -r * np.sin(uu)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(rings), np.arange(sides), indexing="ij")
    a = (i * sides + j).ravel()
    b = (((i + 1) % rings) * sides + j).ravel()
    c = (((i + 1) % rings) * sides + (j + 1) % sides).ravel()
    d = (i * sides + (j + 1) % sides).ravel()
    faces = np.concatenate([np.stack([a, c, d], 1), np.stack([a, b, c], 1)])  # CCW seen from outside
    return v, faces


def plane(n: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Square [-1, 1]^2 in the XZ plane facing +y, n x n quads."""
    g = np.linspace(-1, 1, n + 1)
    x, z = np.meshgrid(g, g, indexing="ij")
    v = np.stack([x, np.zeros_like(x), z], axis=-1).reshape(-1, 3)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, d, c], 1), np.stack([a, c, b], 1)])
    return v, faces


BUILTINS = {
    "sphere": lambda: icosphere(4),  # 5,120 faces
    "sphere_coarse": lambda: icosphere(1),  # 80 faces: shows Gouraud's limits
    "sphere_fine": lambda: icosphere(6),  # 81,920 faces
    "uv_sphere": lambda: uv_sphere(32, 64),
    "cube": cube,
    "torus": torus,
    "plane": lambda: plane(1),
    "plane_fine": lambda: plane(64),
}
_ICOSPHERE = re.compile(r"icosphere([0-7])$")


def builtin_names() -> list[str]:
    return sorted(BUILTINS) + [f"icosphere{k}" for k in range(8)]


@lru_cache(maxsize=64)
def _builtin_arrays(name: str):
    m = _ICOSPHERE.match(name)
    if m:
        return icosphere(int(m.group(1)))
    return BUILTINS[name]()


# Arrays read from files, by (path, mtime, size): a reloaded scene reuses them. Big meshes
# are not kept (their arrays would double the memory of every later load).
_FILE_CACHE: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
FILE_CACHE_ENTRIES = 32
FILE_CACHE_MAX_FACES = 1_000_000


def _file_arrays(path: str, mtime_ns: int, size: int):
    key = (path, mtime_ns, size)
    hit = _FILE_CACHE.get(key)
    if hit is not None:
        return hit
    arrays = read_direct(path) or _trimesh_arrays(path)
    if arrays[1].shape[0] <= FILE_CACHE_MAX_FACES:
        if len(_FILE_CACHE) >= FILE_CACHE_ENTRIES:
            _FILE_CACHE.pop(next(iter(_FILE_CACHE)))
        _FILE_CACHE[key] = arrays
    return arrays


def _trimesh_arrays(path: str):
    import trimesh  # slow to import: only when a mesh file is not binary PLY or STL

    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds; all mean "cannot read"
        raise MeshError(path, None, f"cannot read mesh: {type(exc).__name__}: {exc}") from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(path, None, "file holds no triangle mesh")
    positions = np.asarray(loaded.vertices, dtype=np.float64)
    faces = np.asarray(loaded.faces, dtype=np.int64)
    check_fits(path, positions.shape[0], faces.shape[0])
    return positions, faces


def validate_arrays(positions: np.ndarray, faces: np.ndarray, where: str) -> None:
    """Refuse what no renderer can draw: no faces, bad indices, non-finite vertices."""
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.shape[0] == 0:
        raise MeshError(where, None, "mesh has no triangle faces")
    if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] == 0:
        raise MeshError(where, None, "mesh has no vertices")
    if (faces.dtype.kind != "u" and faces.min() < 0) or faces.max() >= positions.shape[0]:
        raise MeshError(where, None, f"face index out of range (mesh has {positions.shape[0]} vertices)")
    # A NaN or an Inf makes the sum NaN or Inf: one pass without a (V, 3) mask; only a sum
    # that overflowed on huge but finite float64 coordinates needs the element-wise test.
    with np.errstate(over="ignore", invalid="ignore"):
        total = positions.sum(dtype=np.float64)
    if not np.isfinite(total) and not np.isfinite(positions).all():
        raise MeshError(where, None, "mesh has non-finite (NaN or Inf) vertex coordinates")


def resolve_mesh_path(spec: str, base_dir: str) -> str:
    """The file a mesh path names: as given if absolute, else relative to ``base_dir``."""
    return spec if os.path.isabs(spec) else os.path.join(base_dir, spec)


def check_mesh_path(spec: str, base_dir: str) -> str:
    """The path of mesh file ``spec`` (relative to ``base_dir``); MeshError if it is missing,
    a directory or of a format not read."""
    path = resolve_mesh_path(spec, base_dir)
    if not os.path.exists(path):
        raise MeshError(path, None, "mesh file not found")
    if os.path.isdir(path):
        raise MeshError(path, None, "mesh path is a directory, not a file")
    if not path.lower().endswith(MESH_SUFFIXES):
        raise MeshError(path, None, "unsupported mesh format; use one of " + " ".join(MESH_SUFFIXES))
    return path


def load_mesh(spec: str, base_dir: str, smooth: bool = True, where: str | None = None) -> Mesh:
    """Resolve ``builtin:NAME`` or a file path (relative to ``base_dir``) to a :class:`Mesh`."""
    if spec.startswith("builtin:"):
        name = spec[len("builtin:") :]
        if name not in BUILTINS and not _ICOSPHERE.match(name):
            raise MeshError(
                where,
                None,
                f"unknown built-in mesh {spec!r}; known: " + ", ".join("builtin:" + n for n in builtin_names()),
            )
        positions, faces = _builtin_arrays(name)
        return build_mesh(positions, faces, smooth, spec)
    path = check_mesh_path(spec, base_dir)
    st = os.stat(path)
    _report("reading", 0.0)
    positions, faces = _file_arrays(path, st.st_mtime_ns, st.st_size)
    validate_arrays(positions, faces, path)
    _report("normals", 0.0)
    return build_mesh(
        positions, faces, smooth, os.path.basename(path), progress=lambda fraction: _report("normals", fraction)
    )
