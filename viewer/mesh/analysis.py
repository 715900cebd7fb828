"""GL-free analysis of triangle meshes: welding, vertex normals, the closed-mesh test, the
vertex buffer's rows, a cache-friendly order.

Used by :mod:`viewer.mesh.meshes` (smooth normals across seams) and the renderer (back-face
culling of closed meshes, the rows and the triangle order uploaded to the GPU). The passes
are C (viewer/mesh/_mesh_kernels/, the GIL released) where they are built, else NumPy with the
same results (viewer/mesh/kernels_numpy.py; viewer/mesh/kernels.py chooses, VIEWER_KERNELS=numpy
forces it); this module checks their inputs and states their definitions.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels as mesh_kernels

# The passes in use: the compiled module or its NumPy twin (the same functions).
_kernels = mesh_kernels.load()

# A piece encloses a volume when it exceeds this fraction of its bounding cube's (rounding
# of a flat or inside-out piece stays far below it).
MIN_PIECE_VOLUME = 1e-9
# The kernels keep vertex ids in int32 (a mesh with more vertices would not fit in memory).
MAX_KERNEL_VERTICES = 2**31
ALL_HASH_BITS = 2**64 - 1
# covering_triangles' work per vertex row (a sample range and a window position), and the
# largest frame width or height it takes (its sample ranges are int16): viewer/mesh/_mesh_kernels/coverage.c.
COVERING_WORK_BYTES = _kernels.COVERING_WORK_BYTES
COVERING_MAX_FRAME = _kernels.COVERING_MAX_FRAME


def coherent_order(positions: np.ndarray, indices: np.ndarray):
    """(face order, vertex order, renumbered indices): triangles sorted (stably) along a Morton
    curve of their centroids, vertices renumbered in order of first use. One pass in C with a
    radix sort.

    The code of a face is the 30-bit Morton interleave of its centroid's cell in a 1024^3 grid
    over the centroids' box (centroid p0 + p1 + p2 summed in float32; cell = clamp(int((c - lo)
    * float32(1023 / max(hi - lo, 1e-30))), 0, 1023) per axis). Neighbouring triangles then
    share vertices within the GL's small post-transform cache (llvmpipe: about a third fewer
    vertex-shader runs and fetches on the built-in meshes, whose subdivision order scatters
    neighbours). Only the order changes, so a pixel can come out differently only where two
    triangles tie exactly in depth."""
    positions, wide = _coordinates(positions)
    indices, indices_wide = _triangles(indices)
    face_order = np.empty(indices.shape[0], dtype=np.int64)
    vertex_order = np.empty(positions.shape[0], dtype=np.int64)
    renumbered = np.empty(indices.shape, dtype=np.int32)
    used = _kernels.coherent_order(positions, wide, indices, indices_wide, face_order, vertex_order, renumbered)
    return face_order, vertex_order[:used], renumbered


def encloses_volume(
    positions: np.ndarray,
    indices: np.ndarray,
    weld: np.ndarray | None = None,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> bool:
    """True when the triangles bound solids seen from outside by their front faces.

    Conditions, after welding vertices at equal positions (seams; ``weld`` when the caller
    has it from :func:`weld_positions`) and dropping triangles that collapse in the weld:
    every directed edge (a, b) occurs exactly once and so does (b, a) (closed, consistently
    oriented), and every connected piece encloses a positive signed volume
    V = sum p0.(p1 x p2) / 6 > 1e-9 * (largest extent)^3, p relative to the centre of the
    bounding box (small coordinates, small rounding; ``bounds`` when the caller has them from
    :func:`bounds`), so front faces point outward. A ray
    from an eye outside such a surface enters it through a front face before it can reach a
    back face, so with the depth test, culling back faces changes no pixel.
    One pass in C (viewer/mesh/_mesh_kernels/closed.c): edges filed per vertex, union-find pieces.
    """
    positions, wide = _coordinates(positions)
    indices, indices_wide = _triangles(indices)
    weld = weld_positions(positions) if weld is None else _weld_array(weld, positions.shape[0])
    if positions.shape[0] == 0:
        return False
    lo, hi = bounds if bounds is not None else _kernels.bounds(positions, wide)
    try:
        scale = max(float(h) - float(l) for l, h in zip(lo, hi)) ** 3
    except OverflowError:  # an extent past 1e102: no volume can be told from rounding, so not closed
        scale = math.inf
    origin = tuple((float(l) + float(h)) / 2.0 for l, h in zip(lo, hi))
    return _kernels.encloses_volume(positions, wide, indices, indices_wide, weld, origin, MIN_PIECE_VOLUME * scale)


def bounds(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of (V, 3) positions per axis, float64 (exact: min and max only compare);
    one pass in C, where NumPy's axis-0 reductions of a (V, 3) array stride slowly."""
    positions, wide = _coordinates(positions)
    lo, hi = _kernels.bounds(positions, wide)
    return np.array(lo), np.array(hi)


def vertex_normals(
    positions: np.ndarray, indices: np.ndarray, weld: np.ndarray, degenerate_length: float, progress=None
) -> tuple[np.ndarray, int, int]:
    """(normals, degenerate faces, degenerate normals) of a smooth mesh, one pass in C.

    n_v = normalize(sum over faces f at weld(v) of (p1 - p0) x (p2 - p0)) in float64, summed
    in face order (area-weighted: |(p1 - p0) x (p2 - p0)| is twice the face's area); a sum no
    longer than ``degenerate_length`` (a thin sheet whose faces cancel, or only zero-area faces)
    takes the unit normal of the last face at that vertex (every face's corner 0, then corner
    1, then corner 2), or +z; unused vertices get +z. A face is degenerate when its normal is
    no longer than ``degenerate_length``. Normals have the positions' dtype, rounded once.
    ``progress(fraction)`` is called every 65,536 faces."""
    positions, wide = _coordinates(positions)
    indices, indices_wide = _triangles(indices)
    normals = np.empty_like(positions)
    mesh_kernels.note_big_mesh(_kernels, indices.shape[0])
    degenerate_faces, degenerate_normals = _kernels.vertex_normals(
        positions,
        wide,
        indices,
        indices_wide,
        _weld_array(weld, positions.shape[0]),
        normals,
        float(degenerate_length),
        progress,
    )
    return normals, degenerate_faces, degenerate_normals


def interleave(
    positions: np.ndarray, normals: np.ndarray, center, order=None, start: int = 0, stop: int | None = None
) -> np.ndarray:
    """Rows ``start:stop`` of a vertex buffer, (n, 6) float32: (p_v - centre, n_v) with
    v = order[row] (or the row itself), the difference taken in float64, then rounded once.
    One pass in C, no (V, 3) float64 temporaries."""
    positions, wide = _coordinates(positions)
    normals = np.ascontiguousarray(normals, dtype=positions.dtype)
    if normals.shape != positions.shape:
        raise ValueError(f"normals must be {positions.shape}, not {normals.shape}")
    rows = positions.shape[0] if order is None else len(order)
    stop = rows if stop is None else min(stop, rows)
    order, order_wide = (None, 0) if order is None else _ids(order)
    out = np.empty((max(stop - start, 0), 6), dtype=np.float32)
    _kernels.interleave(
        positions, wide, normals, order, order_wide, tuple(float(x) for x in center), start, max(stop, start), out
    )
    return out


def covering_triangles(
    positions: np.ndarray,
    center,
    order,
    indices: np.ndarray,
    model_view_projection,
    size: tuple[int, int],
    front: int = 0,
    out: np.ndarray | None = None,
    work: np.ndarray | None = None,
    bounds: tuple | None = None,
    snap: float = 1.0 / 64.0,
) -> np.ndarray:
    """The rows of ``indices`` (uint32 (F, 3), ids of vertex-buffer rows) that a GL could draw a
    fragment of in a single-sampled ``size`` frame, in their order: a copy.

    Row i of the vertex buffer is q = float32(p_v - centre), v = order[i] (or i), as
    :func:`interleave` writes it; its window position is x = (c_x / c_w + 1) W / 2,
    y = (c_y / c_w + 1) H / 2 with c = MVP (q, 1) in float64, known to within e of the GL's
    float32 one (the rounding of every step bounded, the clip coordinates' through the largest
    |q| from the positions' ``bounds``, which must hold every row, plus ``snap`` pixels for the
    GL's snap to its subpixel grid: 1/64 is 4 steps of llvmpipe's 1/256). A triangle
    is dropped only where no sample centre (k + 1/2, l + 1/2) lies in its window box grown by
    e, or, when ``front`` is +1 (counter-clockwise fronts) or -1 (clockwise) and back faces
    are culled, where its doubled window area A = (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0) has
    front * A < -2 (2e (|x1 - x0| + |y1 - y0| + |x2 - x0| + |y2 - y0|) + 8 e^2). A triangle
    with a vertex not safely in front of the eye (c_w <= 2 d_w, d_w the bound on the GL's c_w)
    is kept, the GL clips it, unless all three are surely behind it (c_w < -2 d_w); a clipped
    part of a triangle in front of the eye projects inside the whole. The triangles kept draw exactly the pixels all
    of them draw. One pass in C over the vertex rows, one over the triangles.

    ``out`` (uint32, at least (F, 3)) and ``work`` (uint8, COVERING_WORK_BYTES a vertex row),
    kept from frame to frame, save the page faults of fresh arrays; the result is a view of
    ``out``."""
    positions, wide = _coordinates(positions)
    order, order_wide = (None, 0) if order is None else _ids(order)
    indices = np.ascontiguousarray(indices, dtype=np.uint32)
    if indices.ndim != 2 or indices.shape[1] != 3:
        raise ValueError(f"triangles must be (F, 3), not {indices.shape}")
    matrix = np.asarray(model_view_projection, dtype=np.float64).reshape(16)
    rows = positions.shape[0] if order is None else order.shape[0]
    if out is None or out.dtype != np.uint32 or out.size < indices.size or not out.flags.c_contiguous:
        out = np.empty(indices.shape, dtype=np.uint32)
    if work is None or work.nbytes < rows * COVERING_WORK_BYTES or not work.flags.c_contiguous:
        work = np.empty(rows * COVERING_WORK_BYTES, dtype=np.uint8)
    lo, hi = bounds if bounds is not None else _kernels.bounds(positions, wide)
    center = np.asarray(center, dtype=np.float64)
    # every |q| is at most this: its float32 rounding included
    extent = float(np.max(np.abs([np.subtract(lo, center), np.subtract(hi, center)]))) * (1.0 + 2.0**-20)
    mesh_kernels.note_big_mesh(_kernels, indices.shape[0])
    kept = _kernels.covering_triangles(
        positions,
        wide,
        order,
        order_wide,
        tuple(float(x) for x in center),
        extent,
        indices,
        tuple(matrix.tolist()),
        float(size[0]),
        float(size[1]),
        int(front),
        float(snap),
        out,
        work,
    )
    out = out.reshape(-1)[: 3 * kept].reshape(kept, 3)
    return out


def weld_positions(positions: np.ndarray, hash_mask: int = ALL_HASH_BITS) -> np.ndarray:
    """For each vertex, the smallest index of a vertex at the same position (int32; -0.0 and
    0.0 are one position): equal for equal positions, and near the vertex's own index, so a
    pass over neighbouring faces touches neighbouring ids.

    One pass in C: a hash table of the coordinates' bits, filled in index order.
    ``hash_mask`` keeps only some bits of the hash (tests force collisions with it)."""
    positions, wide = _coordinates(positions)
    weld = np.empty(positions.shape[0], dtype=np.int32)
    _kernels.weld(positions, wide, weld, hash_mask)
    return weld


def _coordinates(positions) -> tuple[np.ndarray, int]:
    """(C-contiguous float32 or float64 (V, 3), 1 if float64): what the kernels read."""
    positions = np.asarray(positions)
    if positions.dtype != np.float32:
        positions = positions.astype(np.float64, copy=False)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must be (V, 3), not {positions.shape}")
    if positions.shape[0] >= MAX_KERNEL_VERTICES:
        raise ValueError(f"{positions.shape[0]} vertices: the mesh kernels take fewer than 2^31")
    return np.ascontiguousarray(positions), int(positions.dtype == np.float64)


def _ids(indices) -> tuple[np.ndarray, int]:
    """(C-contiguous int32 or int64 ids, 1 if int64). The kernels check every id against the
    vertex count as their first pass reads it (ValueError naming the face)."""
    indices = np.asarray(indices)
    if indices.dtype != np.int32:
        indices = indices.astype(np.int64, copy=False)
    return np.ascontiguousarray(indices), int(indices.dtype == np.int64)


def _triangles(indices) -> tuple[np.ndarray, int]:
    indices, wide = _ids(indices)
    if indices.ndim != 2 or indices.shape[1] != 3:
        raise ValueError(f"triangles must be (F, 3), not {indices.shape}")
    return indices, wide


def _weld_array(weld, count: int) -> np.ndarray:
    weld = np.ascontiguousarray(weld, dtype=np.int32)
    if weld.shape != (count,):
        raise ValueError(f"weld must have one entry per vertex ({count}), not {weld.shape}")
    return weld
