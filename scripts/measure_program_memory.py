"""Memory and time per compiled program variant, for the program cache's bound
(viewer/renderer/programs.py, MAX_PROGRAMS): the default scene drawn headless with 32
variants (1..8 point lights x Phong / Blinn x per fragment / Gouraud), each compiled and
drawn once, as a user reaches them by keys.

    MESA_SHADER_CACHE_DISABLE=true .venv/bin/python scripts/measure_program_memory.py

Prints one line: the process's RSS growth per variant (the driver's code and state: on
llvmpipe its JIT-compiled shaders) and the median compile + first draw (without the
variable, Mesa's on-disk shader cache serves the second run: much faster, less memory).
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time

import viewer
from viewer.features import derive_features
from viewer.renderer import HeadlessRenderer


def rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def main() -> None:
    scene = viewer.load_scene(os.path.join(os.path.dirname(__file__), "..", "assets", "scenes", "default.toml"))
    base = derive_features(scene)
    variants = [
        dataclasses.replace(base, point_lights=n, specular=specular, shading=shading)
        for n in range(1, 9)
        for specular in ("phong", "blinn")
        for shading in ("fragment", "vertex")
    ]
    with HeadlessRenderer(size=(64, 48)) as r:
        r.renderer.programs.capacity = len(variants) + 8  # measure them all kept
        r.render(scene)
        before, seconds = rss_bytes(), []
        for features in variants:
            start = time.perf_counter()
            r.render(scene, features=features)
            seconds.append(time.perf_counter() - start)
        grown = rss_bytes() - before
        renderer = r.ctx.info["GL_RENDERER"]
    print(
        f"{renderer}: {len(variants)} variants, {grown / len(variants) / 2**20:.1f} MiB each (RSS), "
        f"compile + first draw median {statistics.median(seconds) * 1e3:.0f} ms"
    )


if __name__ == "__main__":
    main()
