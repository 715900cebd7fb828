"""Time the NumPy reference: a 512x512 frame of a 20,480-triangle icosphere with 4 point lights.

python -m viewer bench --study reference-time [--quick]   # the median of 5 runs (quick: 2), per shading mode
"""

from __future__ import annotations

import os
import statistics
import time

from .. import reference
from ..io.scene_load import scene_from_dict
from .results import write_text


def run(quick: bool, out_dir: str) -> int:
    """Prints one line per shading mode, and writes them to ``out_dir``/reference_time.txt."""
    repeats = 2 if quick else 5
    lights = [{"type": "point", "position": [3 * x, 2.0, 3.0], "color": 0.5} for x in (-1, -0.3, 0.3, 1)]
    scene = scene_from_dict(
        {
            "render": {"size": [512, 512]},
            "camera": {"eye": [0, 0, 3.2]},
            "lights": lights,
            "objects": [{"mesh": "builtin:icosphere5"}],
        }
    )
    faces = scene.objects[0].geometry.face_count
    lines = []
    for shading in ("fragment", "vertex"):
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            img = reference.render(scene, shading=shading)
            times.append(time.perf_counter() - t)
        covered = int((img[..., 3] > 0).sum())
        lines.append(
            f"reference {shading:8s} 512x512, {faces} triangles, 4 lights, {covered} covered px: "
            f"median {statistics.median(times):.3f} s (min {min(times):.3f}, n={repeats})"
        )
        print(lines[-1], flush=True)
    write_text(os.path.join(out_dir, "reference_time.txt"), "\n".join(lines) + "\n")
    return 0
