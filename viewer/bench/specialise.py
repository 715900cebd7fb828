"""Frame time of the scene-specialised shader vs the uber shader, per shipped scene; and of
each object drawn with its own variant vs every object with the scene's union (issue 30).

    python -m viewer bench --study specialise [--quick] [--out DIR]

Both programs draw the same scene into the same 1024x1024 float32 target; frames
alternate between the two so machine noise hits both alike. The time is the wall
time of clear + draw + glFinish (median over the frames after two warm-up frames
of each): on llvmpipe the "GPU" is the CPU, and its timer queries miss the
rasterisation it defers to the flush, so they under-report (0.01 ms for a frame
that takes milliseconds).

The per-object part (``specialise_objects.csv`` / ``.md``) times the mixed scenes
(viewer/bench/mixed_scenes.py) drawn forward with ``specialise="scene"`` and ``"object"``
alternately, and what the extra variants cost: the programs each mode compiles and its
first frame (compile, link, llvmpipe's JIT at the first draw, the draw) in a fresh cache,
with Mesa's shader disk cache off for this process.
"""

from __future__ import annotations

import csv
import glob
import os
import statistics
import sys
import time
from dataclasses import replace

import viewer
from viewer import resources
from viewer.bench.mixed_scenes import one_shiny_of, one_textured_of, plane_and_sphere
from viewer.features import derive_features
from viewer.renderer import HeadlessRenderer, Renderer


def time_frames(
    renderer: HeadlessRenderer, scene, size, variants: dict, frames: int, modes: dict | None = None
) -> dict[str, float]:
    """Median ms of clear + draw + glFinish per variant, frames alternating between them;
    ``modes``: name -> the renderer's ``specialise`` for that variant (default: as it is)."""
    ctx = renderer.ctx
    draw, _ = renderer.target(size)
    samples = {name: [] for name in variants}
    before = renderer.renderer.specialise
    try:
        for i in range(frames + 2):
            for name, features in variants.items():
                renderer.renderer.specialise = (modes or {}).get(name, before)
                ctx.finish()
                start = time.perf_counter()
                draw.use()
                draw.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
                renderer.renderer.draw(scene, size, features, flip_y=True)
                ctx.finish()
                if i >= 2:
                    samples[name].append((time.perf_counter() - start) * 1e3)
    finally:
        renderer.renderer.specialise = before
    return {name: statistics.median(v) for name, v in samples.items()}


def mixed_cases(quick: bool) -> list[tuple[str, object, tuple]]:
    """(label, scene, size) of the per-object part: the issue's plane and sphere at 1024x768,
    then 1 shiny of N and 1 textured of N spheres at several N."""
    if quick:
        return [
            ("plane_and_sphere", plane_and_sphere((128, 96)), (128, 96)),
            ("1 shiny of 4", one_shiny_of(4), (96, 96)),
            ("1 textured of 4", one_textured_of(4), (96, 96)),
        ]
    size = (512, 512)
    cases = [("plane_and_sphere", plane_and_sphere((1024, 768)), (1024, 768))]
    cases += [(f"1 shiny of {n}", one_shiny_of(n, size), size) for n in (4, 16, 64)]
    cases += [(f"1 textured of {n}", one_textured_of(n, size), size) for n in (4, 16, 64)]
    return cases


def first_frame(renderer: HeadlessRenderer, scene, size, mode: str) -> tuple[int, float]:
    """(programs compiled, ms of the first frame) of ``scene`` under ``mode`` in a fresh
    Renderer on the same context: every program compiled, linked and JIT-compiled anew."""
    fresh = Renderer(renderer.ctx, policy=replace(renderer.renderer.policy, deferred=False), specialise=mode)
    draw, _ = renderer.target(size)
    try:
        renderer.ctx.finish()
        start = time.perf_counter()
        draw.use()
        draw.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        fresh.draw(scene, size, derive_features(scene), flip_y=True)
        renderer.ctx.finish()
        return len(fresh.variants.in_use()), (time.perf_counter() - start) * 1e3
    finally:
        fresh.release()


def per_object_rows(renderer: HeadlessRenderer, quick: bool, frames: int) -> list[dict]:
    """The per-object part: frame times per scene vs per object (forward), and the compiles."""
    rows = []
    with renderer.renderer.using(deferred=False):  # the deferred pass is the union's either way
        for label, scene, size in mixed_cases(quick):
            features = derive_features(scene)
            modes = {"scene": "scene", "object": "object"}
            t = time_frames(renderer, scene, size, {"scene": features, "object": features}, frames, modes)
            compiles = {mode: first_frame(renderer, scene, size, mode) for mode in modes}
            rows.append(
                {
                    "scene": label,
                    "size": f"{size[0]}x{size[1]}",
                    "objects": len(scene.objects),
                    "per_scene_ms": t["scene"],
                    "per_object_ms": t["object"],
                    "speedup": t["scene"] / t["object"],
                    "programs_per_scene": compiles["scene"][0],
                    "programs_per_object": compiles["object"][0],
                    "first_frame_per_scene_ms": compiles["scene"][1],
                    "first_frame_per_object_ms": compiles["object"][1],
                }
            )
            r = rows[-1]
            print(
                f"{label:20s} {r['size']:>9s} per scene {r['per_scene_ms']:8.2f} ms  per object "
                f"{r['per_object_ms']:8.2f} ms  {r['speedup']:.2f}x  programs {r['programs_per_scene']} -> "
                f"{r['programs_per_object']}  first frame {r['first_frame_per_scene_ms']:.0f} -> "
                f"{r['first_frame_per_object_ms']:.0f} ms",
                file=sys.stderr,
            )
    return rows


def per_object_table(rows: list[dict], gl: str, frames: int) -> list[str]:
    lines = [
        f"{gl}, forward, wall time of clear + draw + glFinish, median of {frames} frames alternating per scene / "
        "per object; first frame: a fresh program cache, Mesa's shader disk cache off",
        "",
        "| scene | size | per scene (ms) | per object (ms) | per scene / per object | programs | first frame (ms) |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['scene']} | {r['size']} | {r['per_scene_ms']:.1f} | {r['per_object_ms']:.1f} | {r['speedup']:.2f}x "
        f"| {r['programs_per_scene']} -> {r['programs_per_object']} "
        f"| {r['first_frame_per_scene_ms']:.0f} -> {r['first_frame_per_object_ms']:.0f} |"
        for r in rows
    ]
    return lines


def write_rows(out_dir: str, name: str, rows: list[dict], lines: list[str]) -> None:
    """``name``.csv (the rows) and ``name``.md (the table) in ``out_dir``."""
    with open(os.path.join(out_dir, f"{name}.csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    with open(os.path.join(out_dir, f"{name}.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def run(quick: bool, out_dir: str) -> int:
    """The study: ``specialise.csv`` / ``.md`` (specialised vs uber) and ``specialise_objects.csv`` /
    ``.md`` (per object vs per scene), the tables in docs/specialisation.md, in ``out_dir``."""
    size, frames = ((96, 96), 3) if quick else ((1024, 1024), 9)
    rows = []
    os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")  # first frames compile for real
    with HeadlessRenderer(specialise="scene") as renderer:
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
        object_rows = per_object_rows(renderer, quick, frames)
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
    write_rows(out_dir, "specialise", rows, lines)
    write_rows(out_dir, "specialise_objects", object_rows, per_object_table(object_rows, gl, frames))
    return 0
