"""Time a scene save (tomlkit edit + the loader's read-back check + atomic write) and an
undo step (a snapshot of the scene), for docs/viewer.md.

    .venv/bin/python scripts/measure_saving.py
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
import tracemalloc

import viewer
from viewer.app.document.history import History
from viewer.io.scene_save import write_scene


def main() -> None:
    folder = tempfile.mkdtemp()
    for name in ("default", "many_lights"):
        scene = viewer.load_scene(os.path.join("assets", "scenes", f"{name}.toml"))
        scene.objects[0].material.shininess = 77.0
        times = []
        for _ in range(20):
            start = time.perf_counter()
            write_scene(scene, os.path.join(folder, "saved.toml"))
            times.append(time.perf_counter() - start)
        history = History(scene)
        tracemalloc.start()
        before = tracemalloc.take_snapshot()
        start = time.perf_counter()
        for k in range(200):
            scene.objects[0].material.shininess = float(k)
            history.record(scene)
        step = (time.perf_counter() - start) / 200
        grown = sum(d.size_diff for d in tracemalloc.take_snapshot().compare_to(before, "filename"))
        tracemalloc.stop()
        start = time.perf_counter()
        for _ in range(1000):
            history.record(scene)
        unchanged = (time.perf_counter() - start) / 1000
        print(
            f"{name}: {len(scene.lights)} lights; save median {statistics.median(times) * 1e3:.1f} ms; "
            f"an undo step {step * 1e3:.2f} ms, {grown / 200 / 1024:.1f} KiB; "
            f"the per-frame check with nothing changed {unchanged * 1e6:.0f} us"
        )


if __name__ == "__main__":
    main()
