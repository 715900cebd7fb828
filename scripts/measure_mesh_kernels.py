"""What the NumPy mesh passes cost against the compiled ones: one-shot renders of a big torus
PLY (`python -m viewer render`, a fresh process each, VIEWER_KERNELS=c and =numpy interleaved)
and each pass in-process, medians of a few runs.

    .venv/bin/python scripts/measure_mesh_kernels.py [--faces 1000000,4000000] [--runs 3] [--size 512x512]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from viewer.bench.speed.bigmesh import torus_arrays
from viewer.io.ply import write_binary_ply
from viewer.transforms import look_at, perspective

SCENE = """[render]
size = [{w}, {h}]
[camera]
eye = [0.0, 1.6, 3.2]
fov_y = 40.0
[[lights]]
type = "point"
position = [2.0, 3.0, 3.0]
[[objects]]
mesh = "{mesh}"
rotate = [0.0, 30.0, 0.0]
"""


def _torus(faces: int):
    sides = int(round((faces / 2 / 2) ** 0.5))  # rings = 2 sides: 4 sides^2 faces
    return torus_arrays(faces // (2 * sides), sides)


def _passes(kernels, positions, faces, size):
    """Seconds of each pass a load and a first frame run, on one backend."""
    from viewer.mesh import analysis as mesh_analysis

    mesh_analysis._kernels = kernels
    times = {}

    def timed(name, call):
        start = time.perf_counter()
        result = call()
        times[name] = time.perf_counter() - start
        return result

    weld = timed("weld", lambda: mesh_analysis.weld_positions(positions))
    normals = timed("normals", lambda: mesh_analysis.vertex_normals(positions, faces, weld, 1e-12)[0])
    lo, hi = timed("bounds", lambda: mesh_analysis.bounds(positions))
    timed("closed", lambda: mesh_analysis.encloses_volume(positions, faces, weld, (lo, hi)))
    timed("order", lambda: mesh_analysis.coherent_order(positions, faces))
    center = (lo + hi) / 2
    timed("rows", lambda: mesh_analysis.interleave(positions, normals, center))
    mvp = perspective(40.0, size[0] / size[1], 0.1, 100.0) @ look_at((0.0, 1.6, 3.2), (0, 0, 0), (0, 1, 0))
    ids = faces.astype(np.uint32)
    timed("covering", lambda: mesh_analysis.covering_triangles(positions, center, None, ids, mvp, size, 1))
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--faces", default="1000000,4000000")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--size", default="512x512")
    args = parser.parse_args()
    size = tuple(int(x) for x in args.size.split("x"))
    from viewer.mesh import _mesh_kernels
    from viewer.mesh import kernels_numpy as mesh_kernels_numpy

    backends = {"c": _mesh_kernels, "numpy": mesh_kernels_numpy}
    with tempfile.TemporaryDirectory() as tmp:
        for count in (int(x) for x in args.faces.split(",")):
            positions, faces = _torus(count)
            path = os.path.join(tmp, f"t{count}.ply")
            write_binary_ply(path, positions, faces)
            scene = os.path.join(tmp, f"t{count}.toml")
            with open(scene, "w") as f:
                f.write(SCENE.format(w=size[0], h=size[1], mesh=os.path.basename(path)))
            renders = {name: [] for name in backends}
            for _ in range(args.runs):
                for name in backends:
                    env = {**os.environ, "VIEWER_KERNELS": name}
                    start = time.perf_counter()
                    subprocess.run(
                        [sys.executable, "-m", "viewer", "render", scene, "-o", os.path.join(tmp, f"{name}.png")],
                        check=True,
                        env=env,
                        cwd=tmp,
                        stderr=subprocess.DEVNULL,
                    )
                    renders[name].append(time.perf_counter() - start)
            passes = {
                name: [_passes(kernels, positions, faces, size) for _ in range(args.runs)]
                for name, kernels in backends.items()
            }
            print(f"{len(faces)} faces, {len(positions)} vertices, {size[0]}x{size[1]}, median of {args.runs}:")
            c, n = statistics.median(renders["c"]), statistics.median(renders["numpy"])
            print(f"  render (one-shot process)  c {c:7.3f} s   numpy {n:7.3f} s   x{n / c:5.2f}")
            for stage in passes["c"][0]:
                c = statistics.median(t[stage] for t in passes["c"])
                n = statistics.median(t[stage] for t in passes["numpy"])
                print(f"  {stage:<26} c {c:7.3f} s   numpy {n:7.3f} s   x{n / max(c, 1e-9):5.1f}")


if __name__ == "__main__":
    main()
