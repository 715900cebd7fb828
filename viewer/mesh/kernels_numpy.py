"""The mesh passes of viewer/mesh/_mesh_kernels/*.c in NumPy: the same functions with the same
arguments, results and errors, for an install without a C compiler (viewer/mesh/kernels.py
picks one). viewer/mesh/analysis.py and viewer/io/ (mesh_readers.py, ply.py, stl.py) state the definitions.

Every result is the C pass's, bit for bit: each floating-point step is the same IEEE
operation in the same order (NumPy's elementwise ufuncs never fuse a multiply and an add, as
the C is compiled with -ffp-contract=off), and the sums the C makes in a loop are made in the
same order (np.bincount adds its weights in input order, as the C loop does). Only the cost
differs: several passes over arrays instead of one loop (the OBJ passes, kernels_numpy_obj.py,
read plain files in bulk and any other line by line).
"""

from __future__ import annotations

import functools

import numpy as np

from .kernels_numpy_obj import obj_counts, obj_fill  # noqa: F401  (the module's OBJ passes)

# The C pass's work per vertex row (viewer/mesh/_mesh_kernels/coverage.c: int16 sample ranges, 8
# bytes, and a float32 window position and bound, 12), so callers size one buffer for either.
COVERING_WORK_BYTES = 20
COVERING_MAX_FRAME = 32767
GL_ROUNDING = 10.0 / 16777216.0
PROGRESS_FACES = 1 << 16


def _quiet(kernel):
    """The pass without NumPy's floating-point warnings: the C computes the same infinities and
    NaNs silently (a mesh with them is refused or drawn as the C's would be)."""

    @functools.wraps(kernel)
    def quiet(*args):
        with np.errstate(all="ignore"):
            return kernel(*args)

    return quiet


def _bad_triangle(flat_position: int, count: int):
    return ValueError(f"triangle ids must lie in [0, {count}): face {flat_position // 3} has one outside")


def _check_ids(ids: np.ndarray, count: int) -> None:
    """ValueError for the first id (in memory order) outside [0, count), as the C passes read them."""
    flat = ids.reshape(-1)
    outside = (flat < 0) | (flat >= count)
    if outside.any():
        raise _bad_triangle(int(np.argmax(outside)), count)


def _check_weld(weld: np.ndarray, count: int) -> None:
    outside = (weld < 0) | (weld >= count)
    if outside.any():
        raise ValueError(f"weld ids must lie in [0, {count}): vertex {int(np.argmax(outside))}'s is outside")


def _rows(positions, wide):
    return np.asarray(positions).reshape(-1, 3)


def bounds(positions, wide):
    """((min x, y, z), (max x, y, z)) as Python floats; no vertices: zeros."""
    p = _rows(positions, wide)
    if p.shape[0] == 0:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    # column by column: NumPy's axis-0 reductions of a (V, 3) array stride slowly
    lo = np.array([p[:, k].min() for k in range(3)], dtype=np.float64)
    hi = np.array([p[:, k].max() for k in range(3)], dtype=np.float64)
    for extreme in (lo, hi):  # the C keeps the first of equal values: of +0.0 and -0.0, the first met
        for k in np.nonzero(extreme == 0.0)[0]:
            extreme[k] = p[np.argmax(p[:, k] == 0.0), k]
    return tuple(float(x) for x in lo), tuple(float(x) for x in hi)


def weld(positions, wide, out, hash_mask):
    """out[v] = the smallest index of a vertex with v's coordinate bits (-0.0 as +0.0). The C
    hashes; here the rows are sorted (stably) by their bits, so ``hash_mask`` changes nothing."""
    p = _rows(positions, wide)
    count = p.shape[0]
    if count == 0:
        return None
    bits = np.ascontiguousarray(p).view(np.uint64 if wide else np.uint32).copy()
    bits[bits == (np.uint64(1) << np.uint64(63) if wide else np.uint32(1 << 31))] = 0  # -0.0 is +0.0
    order = np.lexsort((bits[:, 2], bits[:, 1], bits[:, 0]))
    ordered = bits[order]
    new = np.empty(count, dtype=bool)
    new[0] = True
    np.any(ordered[1:] != ordered[:-1], axis=1, out=new[1:])
    first = order[new]  # the stable sort: a group's first is its smallest index
    group = np.cumsum(new) - 1
    result = np.empty(count, dtype=np.int32)
    result[order] = first[group]
    out[...] = result
    return None


def _face_normals(p, faces, origin=(0.0, 0.0, 0.0)):
    """(p1 - p0) x (p2 - p0) per face in float64, p relative to ``origin``: corner_normal's steps."""
    p0, e1, e2 = [], [], []
    for k in range(3):  # a column at a time: gathers of single values, float64 once
        column = p[:, k].astype(np.float64) - float(origin[k])
        p0.append(column[faces[:, 0]])
        e1.append(column[faces[:, 1]] - p0[k])
        e2.append(column[faces[:, 2]] - p0[k])
    n = np.empty((faces.shape[0], 3), dtype=np.float64)
    n[:, 0] = e1[1] * e2[2] - e1[2] * e2[1]
    n[:, 1] = e1[2] * e2[0] - e1[0] * e2[2]
    n[:, 2] = e1[0] * e2[1] - e1[1] * e2[0]
    return n, np.stack(p0, axis=1)


def _length3(v):
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])


@_quiet
def vertex_normals(positions, wide, faces, faces_wide, weld_of, out, degenerate_length, progress):
    """Area-weighted normals over welded vertices: mk_vertex_normals (normals.c)."""
    p = _rows(positions, wide)
    faces = np.asarray(faces).reshape(-1, 3)
    weld_of = np.asarray(weld_of)
    count, face_count = p.shape[0], faces.shape[0]
    _check_weld(weld_of, count)
    _check_ids(faces, count)
    n = np.empty((face_count, 3), dtype=np.float64)
    for first in range(0, face_count, PROGRESS_FACES):  # the face normals, reported as the C reports
        last = min(first + PROGRESS_FACES, face_count)
        n[first:last] = _face_normals(p, faces[first:last])[0]
        if progress is not None:
            progress(last / face_count)
    degenerate_faces = int(np.count_nonzero(_length3(n) <= degenerate_length))
    corners = weld_of[faces.reshape(-1)]  # face by face, corner 0, 1, 2: the C loop's order
    total = np.empty((count, 3), dtype=np.float64)
    for k in range(3):
        total[:, k] = np.bincount(corners, weights=np.repeat(n[:, k], 3), minlength=count)
    used = np.zeros(count, dtype=bool)
    used[corners] = True
    roots = weld_of == np.arange(count)
    length = _length3(total)
    unit = roots & (length > degenerate_length)
    total[unit] /= length[unit, None]
    flat = roots & ~unit  # includes NaN lengths, as the C's test does
    total[flat] = (0.0, 0.0, 1.0)
    vanished = flat & used
    degenerate_normals = int(np.count_nonzero(vanished))
    if degenerate_normals:
        # the unit normal of the last face at the vertex, every face's corner 0, then 1, then 2
        corner_major = weld_of[faces.T.reshape(-1)]
        at = np.nonzero(vanished[corner_major])[0]
        last = np.full(count, -1, dtype=np.int64)
        np.maximum.at(last, corner_major[at], at)
        vertices = np.nonzero(vanished)[0]
        face = last[vertices] % face_count
        fn = _face_normals(p, faces[face])[0]
        fl = _length3(fn)
        big = fl > degenerate_length
        fn[big] /= fl[big, None]
        fn[~big] = (0.0, 0.0, 1.0)
        total[vertices] = fn
    out[...] = total[weld_of].astype(out.dtype)
    return degenerate_faces, degenerate_normals


@_quiet
def interleave(positions, wide, normals, order, order_wide, center, start, stop, out):
    """Vertex buffer rows start..stop: (float32(p_v - centre), float32(n_v)): mk_interleave."""
    p = _rows(positions, wide)
    nrm = np.asarray(normals).reshape(-1, 3)
    count = p.shape[0]
    if stop <= start:
        return None
    v = np.arange(start, stop) if order is None else np.asarray(order).reshape(-1)[start:stop]
    outside = (v < 0) | (v >= count)
    if outside.any():
        raise ValueError(f"vertex order must lie in [0, {count}): row {start + int(np.argmax(outside))} is outside")
    out[:, :3] = p[v].astype(np.float64) - np.asarray(center, dtype=np.float64)
    out[:, 3:] = nrm[v]
    return None


def _components(count: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Union-find's result without its loop: each vertex's root, the smallest vertex of its
    connected piece (the C hangs the larger root under the smaller). Hooking by minimum and
    pointer jumping, until no edge joins two roots."""
    parent = np.arange(count, dtype=np.int32)
    while True:
        pa, pb = parent[a], parent[b]
        differ = pa != pb
        if not differ.any():
            return parent
        np.minimum.at(parent, np.maximum(pa, pb)[differ], np.minimum(pa, pb)[differ])
        while True:
            jumped = parent[parent]
            if (jumped == parent).all():
                break
            parent = jumped


@_quiet
def encloses_volume(positions, wide, faces, faces_wide, weld_of, origin, min_volume):
    """Closed, consistently oriented, each piece's signed volume above min_volume: closed.c."""
    p = _rows(positions, wide)
    faces = np.asarray(faces).reshape(-1, 3)
    weld_of = np.asarray(weld_of)
    count = p.shape[0]
    _check_weld(weld_of, count)
    _check_ids(faces, count)
    w = weld_of[faces].astype(np.int64)
    survive = (w[:, 0] != w[:, 1]) & (w[:, 1] != w[:, 2]) & (w[:, 2] != w[:, 0])
    if np.count_nonzero(survive) < 4:
        return False
    kept, w = faces[survive], w[survive]
    a, b = w.reshape(-1), w[:, [1, 2, 0]].reshape(-1)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    # the C's entries, 2 max(a, b) + (a < b) filed under min(a, b), sorted: pairs (2o, 2o + 1)
    key = np.sort((lo.astype(np.uint64) << np.uint64(32)) | (2 * hi + (a < b)).astype(np.uint64))
    even, odd = key[0::2], key[1::2]
    if (
        key.size % 2
        or (even & np.uint64(1)).any()
        or (odd != even + np.uint64(1)).any()
        or (even[1:] <= odd[:-1]).any()
    ):
        return False
    once = a < b  # closed: each edge's other direction joins the same two vertices
    root = _components(count, a[once].astype(np.int32), b[once].astype(np.int32))
    n, p0 = _face_normals(p, kept, origin)
    face_volume = (p0[:, 0] * n[:, 0] + p0[:, 1] * n[:, 1] + p0[:, 2] * n[:, 2]) / 6.0
    volume = np.bincount(w[:, 0], weights=face_volume, minlength=count)  # face order, as the C
    has_face = np.zeros(count, dtype=bool)
    has_face[w[:, 0]] = True
    # each piece's root first (its smallest vertex), then its members in ascending order
    members = np.nonzero(has_face)[0]
    piece = np.bincount(root[members], weights=volume[members], minlength=count)
    piece_has_face = np.zeros(count, dtype=bool)
    piece_has_face[root[members]] = True
    return bool((piece[piece_has_face] > min_volume).all())


def _spread_bits(x: np.ndarray) -> np.ndarray:
    x = x & 0x3FF
    x = (x | (x << 16)) & 0x30000FF
    x = (x | (x << 8)) & 0x300F00F
    x = (x | (x << 4)) & 0x30C30C3
    return (x | (x << 2)) & 0x9249249


@_quiet
def coherent_order(positions, wide, faces, faces_wide, face_out, vertex_out, renumbered):
    """Faces by the Morton code of their float32 centroid (stable), vertices by first use:
    mk_coherent_order (order.c). Returns the number of vertices used."""
    p = _rows(positions, wide)
    faces = np.asarray(faces).reshape(-1, 3)
    count, face_count = p.shape[0], faces.shape[0]
    _check_ids(faces, count)
    if face_count == 0:
        return 0
    if wide:  # the float64 sums rounded to float32 after each add
        centroid = ((p[faces[:, 0]] + p[faces[:, 1]]).astype(np.float32) + p[faces[:, 2]]).astype(np.float32)
    else:
        centroid = (p[faces[:, 0]] + p[faces[:, 1]]) + p[faces[:, 2]]
    lo, hi = centroid.min(axis=0), centroid.max(axis=0)
    extent = hi - lo
    scale = np.float32(1023.0) / np.where(extent > np.float32(1e-30), extent, np.float32(1e-30))
    cells = np.clip(((centroid - lo) * scale).astype(np.int64), 0, 1023).astype(np.uint32)
    code = _spread_bits(cells[:, 0]) | (_spread_bits(cells[:, 1]) << 1) | (_spread_bits(cells[:, 2]) << 2)
    face_order = np.argsort(code, kind="stable")
    ordered = faces[face_order].reshape(-1)
    _, first = np.unique(ordered, return_index=True)
    vertex_order = ordered[np.sort(first)]
    new_id = np.empty(count, dtype=np.int32)
    new_id[vertex_order] = np.arange(vertex_order.size, dtype=np.int32)
    face_out[...] = face_order
    vertex_out[: vertex_order.size] = vertex_order
    renumbered[...] = new_id[ordered].reshape(-1, 3)
    return int(vertex_order.size)


# --- the triangles of a frame that can cover a sample (coverage.c) ---------------------------


def _first_centre(t, size):
    u = np.clip(t + 0.5, 0.0, size + 1.0)
    f = u.astype(np.int32)
    first = f + (f != u) - 1
    return np.maximum(first, 0)


def _last_centre(t, size):
    u = np.clip(t + 0.5, 0.0, size)
    return u.astype(np.int32) - 1


@_quiet
def covering_triangles(
    positions, wide, order, order_wide, center, extent, indices, m, width, height, front, snap, out, work
):
    """The triangles that can cover a sample, written to the start of ``out`` in their order;
    returns how many (mk_covering_triangles: its comment states the test)."""
    p = _rows(positions, wide)
    tri = np.asarray(indices).reshape(-1, 3)
    count = p.shape[0]
    rows = count if order is None else np.asarray(order).size
    if not (1 <= width <= COVERING_MAX_FRAME and 1 <= height <= COVERING_MAX_FRAME):
        raise ValueError(f"frame size must lie in [1, {COVERING_MAX_FRAME}]")
    if front < -1 or front > 1 or not snap >= 0.0:
        raise ValueError("front must be -1, 0 or 1, and snap at least 0")
    if np.asarray(out).size < tri.size:
        raise ValueError("out must hold as many triangles as indices")
    if np.asarray(work).nbytes < rows * COVERING_WORK_BYTES:
        raise ValueError("work must hold COVERING_WORK_BYTES per vertex row")
    d = [
        GL_ROUNDING * ((abs(m[4 * r]) + abs(m[4 * r + 1]) + abs(m[4 * r + 2])) * extent + abs(m[4 * r + 3]))
        for r in range(4)
    ]
    half = 0.5 * (width if width > height else height)
    d_c = d[0] if d[0] > d[1] else d[1]
    bound = (snap + 4.0 * half / 4194304.0, 4.0 * half * d_c, 4.0 * half * d[3], 2.0 * half / 8388608.0)
    d_w = d[3]

    v = np.arange(rows) if order is None else np.asarray(order).reshape(-1)
    outside = (v < 0) | (v >= count)
    if outside.any():
        raise ValueError(f"vertex order ids must lie in [0, {count}): row {int(np.argmax(outside))}'s is outside")
    q = (p[v].astype(np.float64) - np.asarray(center, dtype=np.float64)).astype(np.float32).astype(np.float64)
    q0, q1, q2 = q[:, 0], q[:, 1], q[:, 2]
    del q
    cx = m[0] * q0 + m[1] * q1 + m[2] * q2 + m[3]
    cy = m[4] * q0 + m[5] * q1 + m[6] * q2 + m[7]
    w = m[12] * q0 + m[13] * q1 + m[14] * q2 + m[15]
    del q0, q1, q2
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv_w = 1.0 / w
        nx, ny = cx * inv_w, cy * inv_w
        x, y = (nx + 1.0) * (0.5 * width), (ny + 1.0) * (0.5 * height)
        anx, any_ = np.abs(nx), np.abs(ny)
        n = np.where(anx > any_, anx, any_)
        ax, ay = np.abs(x), np.abs(y)
        a = np.where(ax > ay, ax, ay)
        e = bound[0] + (bound[1] + n * bound[2]) * inv_w + n * bound[3] + a * (5.0 / 8388608.0)
        safe = (w > 2.0 * d_w) & (e < np.inf) & (a < np.inf)
        xs, ys, es = np.where(safe, x, 0.0), np.where(safe, y, 0.0), np.where(safe, e, 0.0)
        # int16 as the C's ranges: the gathers per triangle below move a quarter of int64's bytes
        first_k = np.where(safe, _first_centre(xs - es, width), np.where(w < -2.0 * d_w, -1, 0)).astype(np.int16)
        last_k = np.where(safe, _last_centre(xs + es, width), int(width - 1)).astype(np.int16)
        first_l = np.where(safe, _first_centre(ys - es, height), 0).astype(np.int16)
        last_l = np.where(safe, _last_centre(ys + es, height), int(height - 1)).astype(np.int16)
        del cx, cy, nx, ny, anx, any_, ax, ay, n, a, x, y
        if front:
            wx, wy = xs.astype(np.float32), ys.astype(np.float32)  # the C's WindowVertex
            we = np.where(safe, (e * 1.0001).astype(np.float32), np.float32(np.inf))

    bad = (tri >= rows).any(axis=1)
    if bad.any():
        raise _bad_triangle(3 * int(np.argmax(bad)), rows)
    ia, ib, ic = tri[:, 0], tri[:, 1], tri[:, 2]
    box = lambda lo_, hi_: (
        np.minimum(np.minimum(lo_[ia], lo_[ib]), lo_[ic])  # noqa: E731
        <= np.maximum(np.maximum(hi_[ia], hi_[ib]), hi_[ic])
    )
    keep = box(first_k, last_k)
    keep &= box(first_l, last_l)
    keep &= (first_k[ia] & first_k[ib] & first_k[ic]) != -1
    if front:
        with np.errstate(invalid="ignore", over="ignore"):
            ea, eb, ec = we[ia], we[ib], we[ic]
            e3 = np.where(ea > eb, ea, eb)
            e3 = np.where(e3 > ec, e3, ec).astype(np.float64)
            del ea, eb, ec
            xa, ya = wx[ia].astype(np.float64), wy[ia].astype(np.float64)  # differences in double
            u1, v1 = wx[ib].astype(np.float64) - xa, wy[ib].astype(np.float64) - ya
            u2, v2 = wx[ic].astype(np.float64) - xa, wy[ic].astype(np.float64) - ya
            del xa, ya
            slack = 2.0 * (2.0 * e3 * (np.abs(u1) + np.abs(v1) + np.abs(u2) + np.abs(v2)) + 8.0 * e3 * e3)
            keep &= ~(float(front) * (u1 * v2 - u2 * v1) < -slack)
    kept = tri[keep]
    np.asarray(out).reshape(-1)[: kept.size] = kept.reshape(-1)
    return int(kept.shape[0])
