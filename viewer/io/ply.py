"""The PLY reader (binary, either byte order, and ASCII; positions, texture coordinates,
vertex colours) and the binary PLY writer the benchmarks and tests use.

A big scanned mesh's arrays are read straight from the file (structured reads, face records
in steps; no Python loop over elements, no float64 working copy of the file, no trimesh
import); ASCII numbers by one C pass over the text. What this reader does not recognise
(polygons other than triangles, extra list properties, a PLY naming a texture file) returns
``None`` and is read through trimesh by :mod:`viewer.mesh.meshes` and :mod:`viewer.io.materials`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import MeshError
from .mesh_memory import check_fits

_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}


def _ply_header(f):
    """(format, elements, textured) where elements = [(name, count, [(prop name, dtype | (count
    dtype, item dtype))])] and textured says whether a comment names a texture file."""
    if f.readline().strip() != b"ply":
        return None
    fmt, elements, textured = None, [], False
    while True:
        line = f.readline()
        if not line:
            return None
        words = line.decode("ascii", "replace").split()
        if not words or words[0] in ("comment", "obj_info"):
            textured = textured or (len(words) > 1 and words[1].lower() == "texturefile")
            continue
        if words[0] == "end_header":
            return fmt, elements, textured
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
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


# Vertex properties that carry texture coordinates, in the order they are looked for (the
# names exporters write; trimesh's order), and the colour channels (alpha is not used).
UV_PROPERTIES = (("texture_u", "texture_v"), ("u", "v"), ("s", "t"))
COLOUR_PROPERTIES = ("red", "green", "blue")


class PlyMesh(NamedTuple):
    """A PLY's arrays: positions (V, 3) float32 (all three stored as float) or float64; faces
    (F, 3) int32 or uint32; uvs (V, 2) float64 or None; colours (V, 3) as stored, uint8 or
    float64, or None (only when asked for)."""

    positions: np.ndarray
    faces: np.ndarray
    uvs: np.ndarray | None = None
    colours: np.ndarray | None = None


def read_ply(path: str, attributes: bool = False, ascii: bool = True) -> PlyMesh | None:
    """The arrays of a PLY of triangles, binary (either byte order) or ASCII (``ascii``), the
    vertices' texture coordinates and colours too with ``attributes``; ``None`` for a file
    this reader leaves to trimesh (polygons, list properties besides the faces' corners, a
    texture file named in a comment when ``attributes``, colours neither 8-bit nor float).
    Binary elements are structured reads; ASCII numbers are parsed in one C pass (float64,
    then each property in its declared type, as a binary file would hold it)."""
    with open(path, "rb") as f:
        header = _ply_header(f)
        if header is None:
            return None
        fmt, elements, textured = header
        offset = f.tell()
    order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
    if (order is None and not (ascii and fmt == "ascii")) or (attributes and textured):
        return None
    counts = {name: count for name, count, _ in elements}
    if "vertex" not in counts or "face" not in counts:
        return None
    check_fits(path, counts["vertex"], counts["face"])
    read = _read_binary_elements if order else _read_ascii_elements
    found = read(path, offset, elements, order)
    if found is None:
        return None
    columns, faces = found  # columns(name) -> the vertex property's values, as declared
    props = dict(next(props for name, _, props in elements if name == "vertex"))
    if not {"x", "y", "z"} <= set(props):
        return None
    positions = columns(None)
    if positions is None:
        kind = np.float32 if all(props[axis] == "f4" for axis in "xyz") else np.float64
        positions = _stack(columns, "xyz", kind)
    uvs = colours = None
    if attributes:
        pair = next((pair for pair in UV_PROPERTIES if set(pair) <= set(props)), None)
        uvs = None if pair is None else _stack(columns, pair, np.float64)
        if set(COLOUR_PROPERTIES) <= set(props):
            kinds = {props[channel] for channel in COLOUR_PROPERTIES}
            if kinds == {"u1"}:
                colours = _stack(columns, COLOUR_PROPERTIES, np.uint8)
            elif kinds <= {"f4", "f8"}:
                colours = _stack(columns, COLOUR_PROPERTIES, np.float64)
            else:
                return None  # 16-bit or signed colours: trimesh's scaling applies
    return PlyMesh(positions, faces, uvs, colours)


def _stack(columns, names, dtype) -> np.ndarray:
    out = np.empty((len(columns(names[0])), len(names)), dtype)
    for k, name in enumerate(names):
        out[:, k] = columns(name)
    return out


def _element_fields(name: str, props, order: str):
    """The structured fields of an element's records, or ``None`` for a list this reader
    does not take (the faces' corners are the only list; triangles, checked when read)."""
    fields, lists = [], 0
    for prop, kind in props:
        if kind is None:
            return None
        if isinstance(kind, tuple):
            lists += 1
            if name != "face" or lists > 1 or prop not in ("vertex_indices", "vertex_index"):
                return None
            fields += [("__count", order + kind[0]), ("__corners", order + kind[1], 3)]
        else:
            fields.append((prop, order + kind))
    if name == "face" and (not lists or any(prop in COLOUR_PROPERTIES for prop, _ in props)):
        return None  # no corners, or face colours: trimesh's reading of them applies
    return fields


def _read_binary_elements(path: str, offset: int, elements, order: str):
    """(columns, faces) of a binary PLY's vertex and face elements, else ``None``."""
    vertices = faces = None
    for name, count, props in elements:
        fields = _element_fields(name, props, order)
        if fields is None:
            return None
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
                vertices = data
            else:
                if count and not np.all(data["__count"] == 3):
                    return None  # polygons: trimesh triangulates them
                faces = np.ascontiguousarray(data["__corners"]).astype(
                    np.uint32 if data["__corners"].dtype.kind == "u" else np.int32, copy=False
                )
                del data
        offset += dtype.itemsize * count  # a fixed-size element before or between them: skipped

    def columns(name):
        if name is None:  # the positions as the file's rows are, where they are bare float32 xyz
            bare = vertices.dtype.names == ("x", "y", "z") and vertices.dtype == np.dtype([(a, "=f4") for a in "xyz"])
            return vertices.view(np.float32).reshape(-1, 3) if bare else None
        return vertices[name]

    return columns, faces


def _read_ascii_elements(path: str, offset: int, elements, order=None):
    """(columns, faces) of an ASCII PLY's vertex and face elements, else ``None``: every
    number of the body parsed at once, then each element's rows cut from them (an element's
    rows all hold as many numbers: triangles, scalar properties)."""
    widths = []
    for name, _count, props in elements:
        fields = _element_fields(name, props, "=")
        if fields is None:
            return None
        widths.append(sum(3 if field[0] == "__corners" else 1 for field in fields))
    with open(path, "rb") as f:
        f.seek(offset)
        body = f.read()
    try:  # (a blank text would parse as [-1.0])
        numbers = np.fromstring(body, sep=" ") if body and not body.isspace() else np.empty(0)
    except ValueError:
        raise MeshError(path, None, "ASCII PLY data holds something other than numbers") from None
    del body
    if numbers.size != sum(count * width for (_, count, _), width in zip(elements, widths)):
        return None  # polygons (trimesh triangulates them), or a file trimesh reports on
    at, rows = 0, {}
    for (name, count, _props), width in zip(elements, widths):
        rows[name] = numbers[at : at + count * width].reshape(count, width)
        at += count * width
    types = {name: dict(props) for name, _, props in elements}
    corners = next(k for k, kind in enumerate(types["face"].values()) if isinstance(kind, tuple))
    prop, (_, index_type) = list(types["face"].items())[corners]
    if not np.all(rows["face"][:, corners] == 3):
        return None  # polygons: trimesh triangulates them
    faces = _as_declared(
        path, "face", prop, rows["face"][:, corners + 1 : corners + 4], "u4" if index_type[0] == "u" else "i4"
    )
    names = list(types["vertex"])

    def columns(name):
        if name is None:
            return None
        return _as_declared(path, "vertex", name, rows["vertex"][:, names.index(name)], types["vertex"][name])

    return columns, faces


def _as_declared(path: str, element: str, prop: str, values: np.ndarray, kind: str) -> np.ndarray:
    """ASCII ``values`` (float64) in the property's declared type: floats rounded as a binary
    file would store them, integers checked to be whole and in the type's range."""
    kind = np.dtype(kind)
    if kind.kind == "f":
        return values.astype(kind, copy=False)
    info = np.iinfo(kind)
    if values.size and not (
        np.all(values == np.floor(values)) and values.min() >= info.min and values.max() <= info.max
    ):
        raise MeshError(
            path,
            None,
            f"PLY {element} property {prop!r} holds a value that is not an integer "
            f"{info.min}..{info.max} ({kind.name})",
        )
    return values.astype(kind)


def read_binary_ply(path: str):
    """(positions (V, 3) float32 or float64 as stored, faces (F, 3) int32 or uint32) of a
    binary PLY of triangles, or ``None`` when the file is not one this reader handles."""
    mesh = read_ply(path, ascii=False)
    return None if mesh is None else (mesh.positions, mesh.faces)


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
            chunk = buffer[: n * stride]
            if f.readinto(memoryview(chunk)) != chunk.size:
                raise MeshError(path, None, "PLY file ends inside its face element")
            counts = (
                chunk[::stride]
                if width == 1
                else np.ascontiguousarray(chunk.reshape(n, stride)[:, :width]).view(count_type).ravel()
            )
            if not np.all(counts == 3):
                return None
            rows[first : first + n] = chunk.view(record)["corners"]
    if not index_type.isnative:
        corners.byteswap(inplace=True)  # the bytes were copied as stored
    return corners.view(np.uint32 if index_type.kind == "u" else np.int32)


def write_binary_ply(path: str, positions: np.ndarray, faces: np.ndarray) -> None:
    """A little-endian binary PLY of float32 vertices and uchar-counted int32 triangles
    (the layout scanners and most tools write), for the benchmarks and tests."""
    positions = np.asarray(positions, dtype="<f4")
    record = np.empty(len(faces), np.dtype([("n", "u1"), ("v", "<i4", 3)]))
    record["n"] = 3
    record["v"] = faces
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(positions)}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        positions.tofile(f)
        record.tofile(f)
