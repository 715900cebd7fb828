"""Direct readers for binary PLY, binary STL and OBJ geometry, and the memory a load needs.

Big scanned meshes come as binary PLY or STL: their arrays are read straight from the
file (structured reads, face records in steps; no Python loop over elements, no float64
working copy of the file, no trimesh import); an OBJ's v/f lines by two C passes. Anything
these readers do not recognise (ASCII PLY or STL, polygons other than triangles, extra list
properties) returns ``None`` and is read through trimesh by :mod:`viewer.meshes`.
"""

from __future__ import annotations

import os

import numpy as np

from .errors import MeshError
from .mesh_analysis import _kernels  # the compiled passes (mesh_analysis says how to build them)

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_STL_FACET = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])

# Bytes of process memory per face and per vertex from reading to the first frame, an upper
# bound (float64/int64 arrays; a float32 file's take half): per face the Mesh's indices (24),
# the GL's index buffer (12), the raw face records being read (13), the closed-mesh test's
# directed edges (12) and slack (8); per vertex the Mesh's positions and normals (48) and weld
# (4), the GL's vertex buffer (24), its interleaved staging rows (24) and the closed-mesh
# test's work arrays (29). Measured peaks are under half of it (docs/speed.md, "Big meshes").
LOAD_BYTES_PER_FACE = 24 + 12 + 13 + 12 + 8
LOAD_BYTES_PER_VERTEX = 48 + 4 + 24 + 24 + 29
# Ceiling of the shared process overhead (interpreter, GL driver, shaders, frame targets).
LOAD_BYTES_BASE = 300 * 2**20


def available_memory() -> int:
    """Bytes the kernel says a process can still get without swapping (MemAvailable)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 1 << 62  # unknown: refuse nothing


def load_bytes(vertices: int, faces: int) -> int:
    """Estimated peak bytes to load and draw a mesh: base + V * per-vertex + F * per-face."""
    return LOAD_BYTES_BASE + vertices * LOAD_BYTES_PER_VERTEX + faces * LOAD_BYTES_PER_FACE


def check_fits(path: str, vertices: int, faces: int) -> None:
    """Refuse, before reading the arrays, a mesh whose load would not fit in memory."""
    need, have = load_bytes(vertices, faces), available_memory()
    if need > have:
        raise MeshError(path, None, f"mesh too large for memory: {faces:,} faces and {vertices:,} vertices "
                        f"need about {need / 2**30:.1f} GiB, {have / 2**30:.1f} GiB is available")


def _ply_header(f):
    """(format, elements) where elements = [(name, count, [(prop name, dtype | (count dtype, item dtype))])]."""
    if f.readline().strip() != b"ply":
        return None
    fmt, elements = None, []
    while True:
        line = f.readline()
        if not line:
            return None
        words = line.decode("ascii", "replace").split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "end_header":
            return fmt, elements
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            if words[1] == "list" and len(words) == 5:
                kinds = (_PLY_TYPES.get(words[2]), _PLY_TYPES.get(words[3]))
                elements[-1][2].append((words[4], None if None in kinds else kinds))
            elif len(words) == 3:
                elements[-1][2].append((words[2], _PLY_TYPES.get(words[1])))
            else:
                return None
        else:
            return None


# Vertex properties a PLY may hold and still be geometry only (normals are recomputed).
GEOMETRY_ONLY_PROPERTIES = frozenset({"x", "y", "z", "nx", "ny", "nz"})


def ply_is_geometry_only(path: str) -> bool:
    """Whether a PLY's vertices carry nothing but positions (and normals): no colours or
    texture coordinates for a mesh's own materials to take."""
    with open(path, "rb") as f:
        header = _ply_header(f)
    if header is None:
        return False
    return all({prop for prop, _ in props} <= GEOMETRY_ONLY_PROPERTIES
               for name, _, props in header[1] if name == "vertex")


def read_binary_ply(path: str):
    """(positions (V, 3) float32 or float64 as stored, faces (F, 3) int32 or uint32) of a
    binary PLY of triangles, or ``None`` when the file is not one this reader handles."""
    with open(path, "rb") as f:
        header = _ply_header(f)
        if header is None:
            return None
        fmt, elements = header
        order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
        if order is None:
            return None
        offset = f.tell()
    counts = {name: count for name, count, _ in elements}
    if "vertex" not in counts or "face" not in counts:
        return None
    check_fits(path, counts["vertex"], counts["face"])
    positions = faces = None
    for name, count, props in elements:
        fields, lists = [], 0
        for prop, kind in props:
            if kind is None:
                return None
            if isinstance(kind, tuple):
                lists += 1
                if name != "face" or lists > 1 or prop not in ("vertex_indices", "vertex_index"):
                    return None
                # Triangles only: the count byte is read per face and checked below.
                fields += [("__count", order + kind[0]), ("__corners", order + kind[1], 3)]
            else:
                fields.append((prop, order + kind))
        dtype = np.dtype(fields)
        if name == "face" and len(fields) == 2 and np.dtype(fields[1][1]).itemsize == 4:
            faces = _read_triangles(path, count, offset, np.dtype(fields[0][1]), np.dtype(fields[1][1]))
            if faces is None:
                return None  # polygons: trimesh triangulates them
        elif name in ("vertex", "face"):
            data = np.fromfile(path, dtype=dtype, count=count, offset=offset)
            if data.shape[0] != count:
                raise MeshError(path, None, f"PLY file ends inside its {name} element")
            if name == "vertex":
                if not {"x", "y", "z"} <= set(dtype.names):
                    return None
                kinds = {dtype["x"], dtype["y"], dtype["z"]}
                out = np.float32 if kinds == {np.dtype(order + "f4")} else np.float64
                if dtype.names == ("x", "y", "z") and out == np.float32 and dtype.isnative:
                    positions = data.view(np.float32).reshape(count, 3)  # the file's rows as they are
                else:
                    positions = np.empty((count, 3), out)
                    for k, axis in enumerate("xyz"):
                        positions[:, k] = data[axis]
            else:
                if "__corners" not in dtype.names or (count and not np.all(data["__count"] == 3)):
                    return None  # polygons: trimesh triangulates them
                faces = np.ascontiguousarray(data["__corners"]).astype(
                    np.uint32 if data["__corners"].dtype.kind == "u" else np.int32, copy=False)
            del data
        offset += dtype.itemsize * count  # a fixed-size element before or between them: skipped
    return positions, faces


# Bytes of face records read per step: a buffer this size is reused, where one read of the
# whole element would fault in a fresh array as big as the file's faces and copy it again.
FACE_READ_STEP_BYTES = 4 << 20


def _read_triangles(path: str, count: int, offset: int, count_type: np.dtype, index_type: np.dtype):
    """(F, 3) int32 or uint32 corners of a face element of bare [count, 3 x 4-byte index]
    records, or ``None`` if a face is not a triangle. The records are read in steps into one
    buffer, and each face's 12 corner bytes copied out as one opaque item: a structured read
    copies the unaligned int32 fields one by one, several times slower on a big mesh."""
    width = count_type.itemsize
    stride = width + 12
    record = np.dtype({"names": ["corners"], "formats": ["V12"], "offsets": [width], "itemsize": stride})
    corners = np.empty((count, 3), dtype=index_type.newbyteorder("="))
    rows = corners.view("V12").reshape(-1)
    step = max(1, FACE_READ_STEP_BYTES // stride)
    buffer = np.empty(min(step, max(count, 1)) * stride, dtype=np.uint8)
    with open(path, "rb") as f:
        f.seek(offset)
        for first in range(0, count, step):
            n = min(step, count - first)
            chunk = buffer[:n * stride]
            if f.readinto(memoryview(chunk)) != chunk.size:
                raise MeshError(path, None, "PLY file ends inside its face element")
            counts = chunk[::stride] if width == 1 else np.ascontiguousarray(
                chunk.reshape(n, stride)[:, :width]).view(count_type).ravel()
            if not np.all(counts == 3):
                return None
            rows[first:first + n] = chunk.view(record)["corners"]
    if not index_type.isnative:
        corners.byteswap(inplace=True)  # the bytes were copied as stored
    return corners.view(np.uint32 if index_type.kind == "u" else np.int32)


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


def read_obj_geometry(path: str):
    """(positions (V, 3) float64, faces (T, 3) int64) of an OBJ file's ``v`` and ``f``
    statements, polygons as fans, in two C passes over its text (count, then fill): the
    geometry a plain ``mesh = "x.obj"`` draws (vt, vn, usemtl and groups are skipped; a
    mesh's own materials are read by viewer/obj_files.py). Numbers as written, in float64."""
    with open(path, "rb") as f:
        text = f.read()
    if not text.endswith(b"\n"):
        text += b"\n"  # every line ends in a newline: the C number parsers stop there
    vertices, triangles = _kernels.obj_counts(text)
    check_fits(path, vertices, triangles)
    positions = np.empty((vertices, 3), dtype=np.float64)
    faces = np.empty((triangles, 3), dtype=np.int64)
    bad_line = _kernels.obj_fill(text, positions, faces)
    if bad_line:
        raise MeshError(path, None, f"cannot read mesh (line {bad_line}): a v line takes three numbers, "
                        "an f line vertex numbers (from 1, or negative from the last)")
    return positions, faces


def read_direct(path: str):
    """Arrays of a binary PLY or STL or an OBJ through the direct readers, else ``None``."""
    lower = path.lower()
    if lower.endswith(".ply"):
        return read_binary_ply(path)
    if lower.endswith(".stl"):
        return read_binary_stl(path)
    if lower.endswith(".obj"):
        return read_obj_geometry(path)
    return None


def write_binary_ply(path: str, positions: np.ndarray, faces: np.ndarray) -> None:
    """A little-endian binary PLY of float32 vertices and uchar-counted int32 triangles
    (the layout scanners and most tools write), for the benchmarks and tests."""
    positions = np.asarray(positions, dtype="<f4")
    record = np.empty(len(faces), np.dtype([("n", "u1"), ("v", "<i4", 3)]))
    record["n"] = 3
    record["v"] = faces
    header = ("ply\nformat binary_little_endian 1.0\n"
              f"element vertex {len(positions)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        positions.tofile(f)
        record.tofile(f)
