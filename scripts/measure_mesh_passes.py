"""CPU seconds (the minimum of 5) of each pass over a big mesh, for the viewer checkout named:
docs/speed.md, "Big meshes", compares a checkout from before the C passes with this one.

    python scripts/measure_mesh_passes.py CHECKOUT MESH.ply
"""

import sys
import time

sys.path.insert(0, sys.argv[1])
try:
    try:
        from viewer.io.ply import read_binary_ply
    except ImportError:  # before the PLY reader had its own module
        from viewer.io.mesh_readers import read_binary_ply
    from viewer.mesh import analysis as ma
    from viewer.mesh import meshes
except ImportError:  # a checkout from before the rooms (issue 26)
    from viewer import mesh_analysis as ma  # (old layout)
    from viewer import meshes  # (old layout)
    from viewer.mesh_readers import read_binary_ply  # (old layout)
path = sys.argv[2]


def best(fn, n=5):
    ts = []
    for _ in range(n):
        t = time.thread_time()
        fn()
        ts.append(time.thread_time() - t)
    return min(ts)


p, f = read_binary_ply(path)[:2]
out = {"read": best(lambda: read_binary_ply(path))}
out["weld"] = best(lambda: ma.weld_positions(p))
out["build_mesh (weld + normals)"] = best(lambda: meshes.build_mesh(p, f))
m = meshes.build_mesh(p, f)
if hasattr(ma, "vertex_normals"):
    out["closed"] = best(lambda: ma.encloses_volume(m.positions, m.indices, m.weld, m.bounds))
else:
    out["closed"] = best(lambda: ma.encloses_volume(m.positions - m.center, m.indices, m.weld))
out["coherent order"] = best(lambda: ma.coherent_order(m.positions, m.indices))
out["bounds"] = best(
    lambda: (m.positions.min(axis=0), m.positions.max(axis=0)) if not hasattr(ma, "bounds") else ma.bounds(m.positions)
)
from viewer.renderer import gpu_mesh  # noqa: E402

out["vertex rows"] = best(lambda: gpu_mesh._interleaved(m, m.center))
print(sys.argv[1], {k: round(v, 3) for k, v in out.items()})
