"""The memory a mesh load needs, estimated from its counts before its arrays are read, and
the refusal of one that would not fit."""

from __future__ import annotations

from ..errors import MeshError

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
        raise MeshError(
            path,
            None,
            f"mesh too large for memory: {faces:,} faces and {vertices:,} vertices "
            f"need about {need / 2**30:.1f} GiB, {have / 2**30:.1f} GiB is available",
        )
