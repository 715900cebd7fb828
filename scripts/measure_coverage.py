"""Frames of closed tori drawn whole and drawn from the triangles that can cover a sample
(viewer/renderer/coverage.py), one process, interleaved, medians: where the filter pays.
docs/speed.md, "Big meshes", quotes a run; the software policy's covering_min_density rests on it.

    python scripts/measure_coverage.py [WIDTH HEIGHT] [SCRATCH]

Per torus: a still camera (the filtered list made once, then reused) and a moving one (the eye
moved 1 mm a frame: the pass every frame), 5 rounds of 5 frames each way, render + readback.
"""

import copy
import os
import sys
import tempfile
import time
from dataclasses import replace

import numpy as np

import viewer
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.io.ply import write_binary_ply
from viewer.renderer import HeadlessRenderer

TORI = ((128, 64), (362, 362), (512, 512), (1024, 512), (2048, 1024))  # 16k to 4M faces


def main() -> None:
    size = (int(sys.argv[1]), int(sys.argv[2])) if len(sys.argv) > 2 else (512, 512)
    scratch = sys.argv[3] if len(sys.argv) > 3 else tempfile.mkdtemp(prefix="coverage-")
    print(f"{size[0]}x{size[1]}; ms, median of 5 rounds (each the median of 5 frames)")
    with HeadlessRenderer() as headless:
        # measure every mesh both ways
        every = replace(headless.renderer.policy, covering_min_faces=0, covering_min_density=0.0)
        for rings, sides in TORI:
            positions, faces = torus_arrays(rings, sides)
            name = f"torus_{len(faces)}.ply"
            write_binary_ply(os.path.join(scratch, name), positions, faces)
            scene = viewer.scene_from_dict(
                {
                    "render": {"size": list(size)},
                    "camera": {"eye": [0.0, 1.6, 3.2]},
                    "lights": [{"type": "point", "position": [2.0, 3.0, 3.0]}],
                    "objects": [{"mesh": name}],
                },
                base_dir=scratch,
            )
            image = np.empty((size[1], size[0], 4), np.float32)
            headless.render(scene, out=image)  # the analyses and uploads
            camera, times = copy.deepcopy(scene.camera), {}
            for _ in range(5):
                for filtered in (False, True):
                    headless.renderer.use_policy(replace(every, filter_triangles=filtered))
                    for moving in (False, True):
                        frames = []
                        for _ in range(5):
                            if moving:
                                camera.eye = (camera.eye[0] + 1e-3, camera.eye[1], camera.eye[2])
                            start = time.perf_counter()
                            headless.render(scene, camera=camera, out=image)
                            frames.append(time.perf_counter() - start)
                        times.setdefault((filtered, moving), []).append(sorted(frames)[2])
            ms = {key: 1e3 * float(np.median(value)) for key, value in times.items()}
            kept = headless.renderer.gpu_mesh(scene.objects[0].geometry).covering.count / (3 * len(faces))
            print(
                f"{len(faces):>9,} faces, {len(faces) / (size[0] * size[1]):5.2f} a pixel, {kept:4.0%} kept: "
                f"still {ms[False, False]:6.1f} -> {ms[True, False]:6.1f} ({ms[False, False] / ms[True, False]:.2f}x), "
                f"moving {ms[False, True]:6.1f} -> {ms[True, True]:6.1f} ({ms[False, True] / ms[True, True]:.2f}x)",
                flush=True,
            )
            headless.renderer.forget_meshes()
            os.remove(os.path.join(scratch, name))


if __name__ == "__main__":
    main()
