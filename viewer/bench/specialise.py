"""Frame time of the scene-specialised shader vs the uber shader, per shipped scene.

    python -m viewer bench --study specialise [--quick] [--out DIR]

Both programs draw the same scene into the same 1024x1024 float32 target; frames
alternate between the two so machine noise hits both alike. The time is the wall
time of clear + draw + glFinish (median over the frames after two warm-up frames
of each): on llvmpipe the "GPU" is the CPU, and its timer queries miss the
rasterisation it defers to the flush, so they under-report (0.01 ms for a frame
that takes milliseconds).
"""

from __future__ import annotations

import csv
import glob
import os
import statistics
import sys
import time

import viewer
from viewer import resources
from viewer.features import derive_features
from viewer.renderer import HeadlessRenderer


def time_frames(renderer: HeadlessRenderer, scene, size, variants: dict, frames: int) -> dict[str, float]:
    ctx = renderer.ctx
    draw, _ = renderer.target(size)
    samples = {name: [] for name in variants}
    for i in range(frames + 2):
        for name, features in variants.items():
            ctx.finish()
            start = time.perf_counter()
            draw.use()
            draw.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            renderer.renderer.draw(scene, size, features, flip_y=True)
            ctx.finish()
            if i >= 2:
                samples[name].append((time.perf_counter() - start) * 1e3)
    return {name: statistics.median(v) for name, v in samples.items()}


def run(quick: bool, out_dir: str) -> int:
    """The study: ``specialise.csv`` and ``specialise.md`` (the table in docs/specialisation.md) in ``out_dir``."""
    size, frames = ((96, 96), 3) if quick else ((1024, 1024), 9)
    rows = []
    with HeadlessRenderer() as renderer:
        gl = renderer.ctx.info["GL_RENDERER"]
        scenes = sorted(glob.glob(os.path.join(resources.asset_path("scenes"), "*.toml")))
        for i, path in enumerate(scenes):
            scene = viewer.load_scene(path)
            variants = {"specialised": derive_features(scene), "uber": derive_features(scene, uber=True)}
            t = time_frames(renderer, scene, size, variants, frames)
            rows.append(
                {
                    "scene": os.path.splitext(os.path.basename(path))[0],
                    "specialised_ms": t["specialised"],
                    "uber_ms": t["uber"],
                    "uber_over_specialised": t["uber"] / t["specialised"],
                }
            )
            print(
                f"[{i + 1}/{len(scenes)}] {rows[-1]['scene']:24s} specialised {t['specialised']:8.2f} ms   "
                f"uber {t['uber']:8.2f} ms   uber/specialised {rows[-1]['uber_over_specialised']:.2f}x",
                file=sys.stderr,
            )
    with open(os.path.join(out_dir, "specialise.csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lines = [
        f"{size[0]}x{size[1]}, {gl}, wall time of clear + draw + glFinish, median of {frames} alternating frames",
        "",
        "| scene | specialised (ms) | uber (ms) | uber / specialised |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {r['scene']} | {r['specialised_ms']:.1f} | {r['uber_ms']:.1f} | {r['uber_over_specialised']:.2f}x |"
        for r in rows
    ]
    with open(os.path.join(out_dir, "specialise.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0
