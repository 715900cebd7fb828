"""Time the NumPy reference: a 512x512 frame of a 20,480-triangle icosphere with 4 point lights.

    python bench/reference_time.py      # prints the median of 5 runs, per shading mode
"""

import statistics
import sys
import time

import viewer
from viewer import reference


def main(repeats: int = 5) -> None:
    lights = [{"type": "point", "position": [3 * x, 2.0, 3.0], "color": 0.5} for x in (-1, -0.3, 0.3, 1)]
    scene = viewer.scene_from_dict({"render": {"size": [512, 512]}, "camera": {"eye": [0, 0, 3.2]},
                                    "lights": lights, "objects": [{"mesh": "builtin:icosphere5"}]})
    faces = scene.objects[0].geometry.face_count
    for shading in ("fragment", "vertex"):
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            img = reference.render(scene, shading=shading)
            times.append(time.perf_counter() - t)
        covered = int((img[..., 3] > 0).sum())
        print(f"reference {shading:8s} 512x512, {faces} triangles, 4 lights, {covered} covered px: "
              f"median {statistics.median(times):.3f} s (min {min(times):.3f}, n={repeats})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
