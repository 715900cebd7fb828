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


def _index_type(count: int):
    """int32 where ``count`` ids fit (half the memory of int64 for a big mesh's arrays)."""
    return np.int32 if count < 2**31 else np.int64


# Faces per step where a pass over the faces would otherwise make (F, 3, 3) temporaries.
CHUNK_FACES = 1 << 20


def morton_codes(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """30-bit Morton code of each face's centroid in a 1024^3 grid over the centroids' box."""
    centroids = np.empty((indices.shape[0], 3), dtype=np.float32)
    for start in range(0, indices.shape[0], CHUNK_FACES):
        part = indices[start:start + CHUNK_FACES]
        np.add(positions[part[:, 0]], positions[part[:, 1]], out=centroids[start:start + part.shape[0]],
               casting="unsafe")
        centroids[start:start + part.shape[0]] += positions[part[:, 2]]
    lo, hi = centroids.min(axis=0), centroids.max(axis=0)
    scale = (1023.0 / np.maximum(hi - lo, 1e-30)).astype(np.float32)
    code = np.zeros(indices.shape[0], dtype=np.int64)
    for axis in range(3):
        cells = ((centroids[:, axis] - lo[axis]) * scale[axis]).astype(np.int64)
        code |= _spread_bits(np.clip(cells, 0, 1023)) << axis
    return code


def coherent_order(positions: np.ndarray, indices: np.ndarray):
    """(face order, vertex order, renumbered indices): triangles sorted along a Morton curve
    of their centroids, vertices renumbered in order of first use.

    Neighbouring triangles then share vertices within the GL's small post-transform cache
    (llvmpipe: about a third fewer vertex-shader runs and fetches on the built-in meshes,
    whose subdivision order scatters neighbours). Only the order changes, so a pixel can come
    out differently only where two triangles tie exactly in depth."""
    face_count, vertex_count = indices.shape[0], positions.shape[0]
    _, face_order = sort_with_index(morton_codes(positions, indices), max(1, (face_count - 1).bit_length()))
    faces = indices[face_order]
    flat = faces.ravel()
    # First use of each vertex (unused: flat.size): assigned backwards, the earliest use is
    # written last (repeated indices in an assignment take the last value).
    first = np.full(vertex_count, flat.size, dtype=np.int64)
    first[flat[::-1]] = np.arange(flat.size - 1, -1, -1, dtype=np.int64)
    _, vertex_order = sort_with_index(first, max(1, (vertex_count - 1).bit_length()))
    vertex_order = vertex_order[:np.count_nonzero(first < flat.size)]
    del first
    renumber = np.empty(vertex_count, dtype=_index_type(vertex_count))
    renumber[vertex_order] = np.arange(vertex_order.size)
    return face_order, vertex_order, renumber[faces]


def encloses_volume(positions: np.ndarray, indices: np.ndarray, weld: np.ndarray | None = None) -> bool:
    """True when the triangles bound solids seen from outside by their front faces.

    Conditions, after welding vertices at equal positions (seams; ``weld`` when the caller
    has it from :func:`weld_positions`) and dropping triangles that collapse in the weld:
    every directed edge (a, b) occurs exactly once and so does (b, a) (closed, consistently
    oriented), and every connected piece encloses a positive signed volume
    V = sum p0.(p1 x p2) / 6 (front faces outward). A ray from an eye outside such a surface
    enters it through a front face before it can reach a back face, so with the depth test,
    culling back faces changes no pixel.
    """
    weld = weld_positions(positions) if weld is None else weld
    n = int(weld.max()) + 1
    faces = weld.astype(_index_type(n), copy=False)[indices]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    if not keep.all():
        faces = faces[keep]
    if faces.shape[0] < 4:
        return False
    start, end = faces.ravel(), np.roll(faces, -1, axis=1).ravel()
    # Each edge once as (low, high): the directed edges going up must be exactly the
    # directed edges going down, reversed, each once.
    up = start < end
    upward = np.sort(start[up].astype(np.int64) * n + end[up])
    downward = np.sort(end[~up].astype(np.int64) * n + start[~up])
    if np.any(upward[1:] == upward[:-1]) or not np.array_equal(upward, downward):
        return False
    del upward, downward
    piece = _connected_pieces(n, start[up], end[up])[faces[:, 0]]
    # p0 . (p1 x p2) = p0 . ((p1 - p0) x (p2 - p0)), from float64 coordinate columns in steps.
    signed = np.empty(faces.shape[0])
    columns = [np.ascontiguousarray(positions[:, axis], dtype=np.float64) for axis in range(3)]
    kept = indices if keep.all() else indices[keep]
    for first in range(0, kept.shape[0], 1 << 16):
        part = kept[first:first + (1 << 16)]
        n = face_normal_columns(columns, part)
        signed[first:first + part.shape[0]] = sum(np.take(c, part[:, 0]) * n_axis
                                                  for c, n_axis in zip(columns, n)) / 6.0
    volumes = np.bincount(piece, weights=signed)
    scale = float(np.ptp(positions, axis=0).max()) ** 3
    return bool(np.all(volumes[np.bincount(piece) > 0] > 1e-9 * scale))


def face_normal_columns(columns, faces) -> list[np.ndarray]:
    """(p1 - p0) x (p2 - p0) of ``faces`` from the positions' three float64 coordinate
    columns: [n_x, n_y, n_z], 1-D arrays (no (F, 3) temporaries)."""
    p0 = [np.take(c, faces[:, 0]) for c in columns]
    e1 = [np.take(c, faces[:, 1]) - q for c, q in zip(columns, p0)]
    e2 = [np.take(c, faces[:, 2]) - q for c, q in zip(columns, p0)]
    return [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]


def sort_with_index(keys: np.ndarray, bits: int) -> tuple[np.ndarray, np.ndarray]:
    """(sorted keys' top ``64 - bits`` bits, the order): non-negative int64 ``keys`` < 2**(63 - bits)
    with each element's index packed into the low ``bits`` bits, then one np.sort (a vectorised
    integer sort, several times faster than np.argsort here)."""
    packed = np.sort((keys << np.int64(bits)) | np.arange(keys.size, dtype=np.int64))
    return packed >> np.int64(bits), packed & np.int64((1 << bits) - 1)


def weld_positions(positions: np.ndarray) -> np.ndarray:
    """For each vertex, the smallest index of a vertex at the same position (+ 0.0 turns
    -0.0 into 0.0): equal for equal positions, and near the vertex's own index, so a pass
    over neighbouring faces touches neighbouring ids.

    Vertices are sorted by a hash of their coordinates' bits (:func:`sort_with_index`);
    hash groups holding different positions (rare collisions) are told apart by sorting
    their rows' bytes. np.unique(axis=0) is many times slower, and it imports numpy.ma
    (14 ms) into the start-up."""
    positions = np.asarray(positions)
    if positions.dtype != np.float32:
        positions = positions.astype(np.float64, copy=False)
    bits = np.ascontiguousarray(positions + positions.dtype.type(0.0))
    bits = bits.view(np.uint32 if bits.dtype == np.float32 else np.uint64)
    count = bits.shape[0]
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    index_bits = max(1, (count - 1).bit_length())
    key = bits[:, 0] * np.uint64(0x9E3779B97F4A7C15)
    key ^= bits[:, 1] * np.uint64(0xC2B2AE3D27D4EB4F) + (key >> np.uint64(29))
    key ^= bits[:, 2] * np.uint64(0x165667B19E3779F9) + (key >> np.uint64(31))
    key ^= key >> np.uint64(32)
    key *= np.uint64(0xD6E8FEB86659FD93)
    hashes, order = sort_with_index((key >> np.uint64(index_bits + 1)).view(np.int64), index_bits)
    del key
    same = hashes[1:] == hashes[:-1]  # sorted neighbours with one hash: normally one position
    del hashes
    pairs = np.flatnonzero(same)
    collided = pairs[np.any(bits[order[pairs]] != bits[order[pairs + 1]], axis=1)]
    # Within a hash group the order is by index: its first member is the smallest index.
    starts = np.flatnonzero(np.r_[True, ~same])
    group = np.cumsum(np.r_[True, ~same]) - 1  # in sorted order
    weld = np.empty(count, dtype=np.int64)
    weld[order] = order[starts][group]
    if collided.size:  # different positions under one hash: those groups by their bytes
        members = np.sort(order[np.isin(group, group[collided])])
        weld[members] = members[_weld_by_bytes(bits[members])]
    return weld


def _weld_by_bytes(bits: np.ndarray) -> np.ndarray:
    """weld_positions exactly, by a stable sort of the rows' bytes."""
    rows = np.ascontiguousarray(bits).view(np.dtype((np.void, bits.itemsize * 3))).ravel()
    order = np.argsort(rows, kind="stable")
    ordered = rows[order]
    first = np.empty(rows.size, dtype=bool)
    first[:1] = True
    first[1:] = ordered[1:] != ordered[:-1]
    weld = np.empty(rows.size, dtype=np.int64)
    weld[order] = order[np.flatnonzero(first)][np.cumsum(first) - 1]
    return weld


def _connected_pieces(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected-component label of each of ``n`` vertices under edges (a, b): hook each
    root onto the smallest root it touches, then jump pointers until every vertex points
    at a root; repeat until no edge spans two components."""
    parent = np.arange(n, dtype=_index_type(n))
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
