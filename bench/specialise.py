"""Frame time of the scene-specialised shader vs the uber shader, per shipped scene.

    python bench/specialise.py [--size 1024] [--frames 15] [--markdown]

Both programs draw the same scene into the same 1024x1024 float32 target; frames
alternate between the two so machine noise hits both alike. The time is the wall
time of clear + draw + glFinish (median over the frames after two warm-up frames
of each): on llvmpipe the "GPU" is the CPU, and its timer queries miss the
rasterisation it defers to the flush, so they under-report (0.01 ms for a frame
that takes milliseconds).
"""

from __future__ import annotations

import argparse
import glob
import os
import statistics
import sys
import time

import viewer
from viewer.features import derive_features
from viewer.renderer import HeadlessRenderer

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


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


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--frames", type=int, default=15)
    parser.add_argument("--markdown", action="store_true", help="print a README table")
    args = parser.parse_args(argv)
    size = (args.size, args.size)
    rows = []
    with HeadlessRenderer() as renderer:
        gl = renderer.ctx.info["GL_RENDERER"]
        for path in sorted(glob.glob(os.path.join(ROOT, "assets", "scenes", "*.toml"))):
            scene = viewer.load_scene(path)
            variants = {"specialised": derive_features(scene), "uber": derive_features(scene, uber=True)}
            t = time_frames(renderer, scene, size, variants, args.frames)
            row = {"scene": os.path.splitext(os.path.basename(path))[0], **t,
                   "speedup": t["uber"] / t["specialised"]}
            rows.append(row)
            print(f"{row['scene']:24s} specialised {t['specialised']:8.2f} ms   uber {t['uber']:8.2f} ms   "
                  f"uber/specialised {row['speedup']:.2f}x", file=sys.stderr)
    if args.markdown:
        print(f"{size[0]}x{size[1]}, {gl}, wall time of clear + draw + glFinish, median of {args.frames} alternating frames\n")
        print("| scene | specialised (ms) | uber (ms) | uber / specialised |")
        print("|---|---|---|---|")
        for r in rows:
            print(f"| {r['scene']} | {r['specialised']:.1f} | {r['uber']:.1f} | {r['speedup']:.2f}x |")
    return rows


if __name__ == "__main__":
    main()
