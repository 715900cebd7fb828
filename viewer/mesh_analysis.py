"""GL-free analysis of triangle meshes: welding, the closed-mesh test, a cache-friendly order.

Used by :mod:`viewer.meshes` (smooth normals across seams) and the renderer (back-face
culling of closed meshes, the triangle order uploaded to the GPU).
"""

from __future__ import annotations

import numpy as np


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """10-bit integers -> every third bit (the Morton interleave)."""
    x = x & 0x3FF
    x = (x | (x << 16)) & 0x30000FF
    x = (x | (x << 8)) & 0x300F00F
    x = (x | (x << 4)) & 0x30C30C3
    return (x | (x << 2)) & 0x9249249


def coherent_order(positions: np.ndarray, indices: np.ndarray):
    """(face order, vertex order, renumbered indices): triangles sorted along a Morton curve
    of their centroids, vertices renumbered in order of first use.

    Neighbouring triangles then share vertices within the GL's small post-transform cache
    (llvmpipe: about a third fewer vertex-shader runs and fetches on the built-in meshes,
    whose subdivision order scatters neighbours). Only the order changes, so a pixel can come
    out differently only where two triangles tie exactly in depth."""
    centroids = positions[indices].mean(axis=1)
    lo, hi = centroids.min(axis=0), centroids.max(axis=0)
    cells = ((centroids - lo) / np.maximum(hi - lo, 1e-300) * 1023.0).astype(np.int64)
    code = _spread_bits(cells[:, 0]) | (_spread_bits(cells[:, 1]) << 1) | (_spread_bits(cells[:, 2]) << 2)
    face_order = np.argsort(code)
    faces = indices[face_order]
    flat = faces.ravel()
    first = np.full(positions.shape[0], flat.size)  # first use of each vertex; unused: last
    np.minimum.at(first, flat, np.arange(flat.size))
    vertex_order = np.argsort(first)[:np.count_nonzero(first < flat.size)]
    renumber = np.empty(positions.shape[0], dtype=np.int64)
    renumber[vertex_order] = np.arange(vertex_order.size)
    return face_order, vertex_order, renumber[faces]


def encloses_volume(positions: np.ndarray, indices: np.ndarray) -> bool:
    """True when the triangles bound solids seen from outside by their front faces.

    Conditions, after welding vertices at equal positions (seams) and dropping triangles
    that collapse in the weld: every directed edge (a, b) occurs exactly once and so does
    (b, a) (closed, consistently oriented), and every connected piece encloses a positive
    signed volume V = sum p0.(p1 x p2) / 6 (front faces outward). A ray from an eye
    outside such a surface enters it through a front face before it can reach a back face,
    so with the depth test, culling back faces changes no pixel.
    """
    weld = weld_positions(positions)
    faces = weld[indices]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    faces = faces[keep]
    if faces.shape[0] < 4:
        return False
    n = int(weld.max()) + 1
    start, end = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    forward = np.sort(start * n + end)
    if np.any(forward[1:] == forward[:-1]) or not np.array_equal(forward, np.sort(end * n + start)):
        return False
    once = start < end  # each edge is there in both directions: one is enough to connect
    piece = _connected_pieces(n, start[once], end[once])[faces[:, 0]]
    p = positions[indices[keep]]
    signed = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0
    volumes = np.bincount(piece, weights=signed)
    scale = float(np.ptp(positions, axis=0).max()) ** 3
    return bool(np.all(volumes[np.bincount(piece) > 0] > 1e-9 * scale))


def weld_positions(positions: np.ndarray) -> np.ndarray:
    """An id per vertex, equal for vertices at equal positions: rows sorted by their bytes
    (+ 0.0 turns -0.0 into 0.0). Several times faster than np.unique(axis=0), and it keeps
    numpy.ma (imported by np.unique, 14 ms) out of the start-up."""
    rows = np.ascontiguousarray(positions + 0.0).view(np.dtype((np.void, positions.dtype.itemsize * 3))).ravel()
    order = np.argsort(rows)
    ordered = rows[order]
    first = np.empty(rows.size, dtype=bool)
    first[:1] = True
    first[1:] = ordered[1:] != ordered[:-1]
    weld = np.empty(rows.size, dtype=np.int64)
    weld[order] = np.cumsum(first) - 1
    return weld


def _connected_pieces(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected-component label of each of ``n`` vertices under edges (a, b): hook each
    root onto the smallest root it touches, then jump pointers until every vertex points
    at a root; repeat until no edge spans two components."""
    parent = np.arange(n)
    while True:
        pa, pb = parent[a], parent[b]
        differ = pa != pb
        if not differ.any():
            return parent
        np.minimum.at(parent, np.maximum(pa, pb)[differ], np.minimum(pa, pb)[differ])
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
