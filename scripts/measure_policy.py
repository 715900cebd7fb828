"""The figures a render policy needs, measured on the GL at hand (docs/drivers.md, "Render policies").

For closed tori of each face count (1M, 4M, 16M by default) at the viewer's window size, one
process, the same renderer throughout:

- exact draws (the whole mesh in its own order, as a big mesh is drawn under the hardware
  policy, back faces culled): the first draw after the upload, then the median of the next ones; GPU time by a
  timer query (``ctx.query(time=True)``) and wall clock around ``ctx.finish()``;
- the covering pass (viewer/renderer/coverage.py) on and off: a still camera (its list made
  once, then drawn) and a moving one (the pass every frame), with the pass's own CPU time;
- stand-ins on and off (viewer/mesh/standins.py): making one (a child process) and drawing it;
- the coherent order (viewer/mesh/analysis.py): its sort's seconds, and its exact draws (culled too);
- stepped uploads (Renderer.upload_step): milliseconds a step of 8 to 512 MiB, and how many
  frames the mesh takes to go up at each.

From them, per mesh, the decisions: does the filter pay still / moving, is a stand-in needed
(an exact frame over the frame budget), does the sort repay within a session, which upload step
stays within half a frame budget; and what the hardware policy's own trial (trials.py) switches on. The JSON results file holds every figure; stdout a Markdown
table (scripts/gpu_check.sh puts it in its report).

    python scripts/measure_policy.py [--faces 1M,4M,16M] [--size 1280x800] [--frames 5] [--out FILE.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from dataclasses import asdict, replace

from viewer.bench.speed.bigmesh import torus_arrays
from viewer.context import describe_renderer
from viewer.features import derive_features
from viewer.io.atomic import atomic_write_text
from viewer.mesh import standins
from viewer.mesh.meshes import build_mesh
from viewer.renderer import HeadlessRenderer
from viewer.renderer.gpu_mesh import GpuMesh
from viewer.renderer.policy import HARDWARE, SOFTWARE, choose_policy, is_software_renderer
from viewer.renderer.trials import TRIAL_DRAWS
from viewer.scene import Camera, Light, RenderSettings, Scene, SceneObject

UPLOAD_STEPS_MIB = (8, 32, 128, 512)
EYE = (0.0, 1.6, 3.2)


def face_count(text: str) -> int:
    text = text.strip().upper()
    scale = {"K": 1 << 10, "M": 1 << 20}.get(text[-1:], 1)
    return int(float(text.rstrip("KM")) * scale)


def torus(faces: int):
    """A closed torus of about ``faces`` triangles (2 R S, R = 2 S), float32, as a Mesh."""
    sides = max(4, int(round(math.sqrt(faces / 4))))
    positions, triangles = torus_arrays(2 * sides, sides)
    return build_mesh(positions, triangles, True, f"torus_{len(triangles)}")


def scene_of(mesh, size) -> Scene:
    return Scene(
        objects=[SceneObject(mesh=mesh.name, geometry=mesh)],
        render=RenderSettings(size=tuple(size)),
        camera=Camera(eye=EYE),
        lights=[Light(type="point", position=(2.0, 3.0, 3.0))],
    )


class Timing:
    """Draws of one scene into a HeadlessRenderer's target, timed by a query and the wall clock."""

    def __init__(self, headless, scene, size):
        self.headless, self.scene, self.size = headless, scene, tuple(size)
        self.features = derive_features(scene)
        self.query = headless.ctx.query(time=True)

    def draw(self, camera=None) -> tuple[float, float]:
        """(GPU ms by the timer query, wall ms around finish()) of one frame, readback excluded."""
        ctx, renderer = self.headless.ctx, self.headless.renderer
        target, _ = self.headless.target(self.size)
        target.use()
        target.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.finish()
        start = time.perf_counter()
        with self.query:
            renderer.draw(self.scene, self.size, self.features, camera, flip_y=True, target=target)
        ctx.finish()
        wall = (time.perf_counter() - start) * 1e3
        return self.query.elapsed / 1e6, wall

    def medians(self, frames: int, cameras=None) -> dict:
        gpu, wall = zip(*(self.draw(cameras[k] if cameras else None) for k in range(frames)))
        return {"gpu_ms": statistics.median(gpu), "wall_ms": statistics.median(wall)}


def moving_cameras(frames: int) -> list:
    """The eye turned 1 degree about the vertical axis a frame (a new covering pass each)."""
    out = []
    for k in range(1, frames + 1):
        a = math.radians(k)
        out.append(Camera(eye=(EYE[2] * math.sin(a), EYE[1], EYE[2] * math.cos(a))))
    return out


def measure_uploads(ctx, mesh, budget_ms: float) -> dict:
    rows, total = {}, 0
    GpuMesh(ctx, mesh, reorder=False, analyse=False).release()  # first-time costs (pages, the driver's pools)
    for mib in UPLOAD_STEPS_MIB:
        gpu = GpuMesh(ctx, mesh, reorder=False, analyse=False, stepped=True)
        total = gpu.total_bytes
        times = []
        while not gpu.complete:
            start = time.perf_counter()
            gpu.upload(mib << 20)
            ctx.finish()
            times.append((time.perf_counter() - start) * 1e3)
        rows[mib] = {
            "steps": len(times),
            "median_step_ms": statistics.median(times),
            "total_ms": sum(times),
            "mb_per_s": total / 1e3 / sum(times) if sum(times) > 0 else None,
        }
        gpu.release()
    fitting = [mib for mib, row in rows.items() if row["median_step_ms"] <= budget_ms / 2]
    return {
        "total_bytes": total,
        "by_step_mib": rows,
        "largest_step_within_half_a_frame_mib": max(fitting) if fitting else min(UPLOAD_STEPS_MIB),
    }


def measure(faces: int, size, frames: int, stand_ins: bool) -> dict:
    mesh = torus(faces)
    scene = scene_of(mesh, size)
    result = {"faces": mesh.face_count, "size": list(size)}
    with HeadlessRenderer() as headless:
        chosen = choose_policy(headless.ctx)
        software = is_software_renderer(headless.ctx.info.get("GL_RENDERER", ""))
        budget = chosen.frame_budget_ms
        result["uploads"] = measure_uploads(headless.ctx, mesh, budget)
        # exact: the mesh's own order (a big mesh's under the hardware policy), back faces culled (it
        # is closed), nothing filtered
        own = replace(chosen, filter_triangles=False, analyse_meshes=True, reorder_meshes=False, expected_frames=None)
        headless.renderer.use_policy(own)
        timing = Timing(headless, scene, size)
        first_gpu, first_wall = timing.draw()
        result["exact"] = {"first_gpu_ms": first_gpu, "first_wall_ms": first_wall, **timing.medians(frames)}
        # the covering pass: still (one pass, then its list drawn) and moving (a pass a frame)
        headless.renderer.use_policy(replace(own, filter_triangles=True))
        headless.renderer.forget_meshes()
        timing.draw()  # the upload and the first pass
        still = timing.medians(frames)
        cameras = moving_cameras(frames)
        moving = timing.medians(frames, cameras)
        covering = headless.renderer.gpu_mesh(mesh).covering
        applies = covering is not None
        result["filter"] = {
            "applies": applies,
            "still": still,
            "moving": moving,
            "pass_ms": covering.last_pass_s * 1e3 if applies else None,
            "kept": covering.count / mesh.indices.size if applies else None,
        }
        # the coherent order (what the software policy sorts a big mesh into in the viewer)
        start = time.perf_counter()
        headless.renderer.use_policy(replace(own, reorder_meshes=True))
        headless.renderer.forget_meshes()
        headless.renderer.gpu_mesh(mesh)
        sort_s = time.perf_counter() - start
        timing.draw()
        ordered = timing.medians(frames)
        saved = result["exact"]["gpu_ms"] - ordered["gpu_ms"]
        result["coherent_order"] = {
            "sort_and_upload_s": sort_s,
            **ordered,
            "frames_to_repay": sort_s * 1e3 / saved if saved > 0 else None,
        }
        headless.renderer.forget_meshes()
        # the hardware policy's own trial (viewer/renderer/trials.py) on this GL: what it switches on
        with HeadlessRenderer(ctx=headless.ctx, policy=HARDWARE) as trying:
            for _ in range(2 * TRIAL_DRAWS + 1):
                trying.render(scene)
            result["hardware_trial"] = (trying.renderer.trials.results() or [None])[0]
        if stand_ins:
            start = time.perf_counter()
            stand_in = standins.simplify_apart(mesh, SOFTWARE.stand_in_faces)
            simplify_s = time.perf_counter() - start
            headless.renderer.use_policy(own)
            small = Timing(headless, scene_of(stand_in, size), size)
            small.draw()
            result["stand_in"] = {"faces": stand_in.face_count, "simplify_s": simplify_s, **small.medians(frames)}
    # a frame's time as the policy's rules read it: the timer query's on a GPU, the wall clock's on a
    # CPU rasteriser (llvmpipe's queries miss most of a frame: its binning and setup)
    exact_ms, filtered = result["exact"]["wall_ms" if software else "gpu_ms"], result["filter"]
    result["decisions"] = {
        "filter_pays_still": applies and filtered["still"]["wall_ms"] < result["exact"]["wall_ms"],
        "filter_pays_moving": applies and filtered["moving"]["wall_ms"] < result["exact"]["wall_ms"],
        "stand_in_needed": exact_ms > budget,
        "coherent_order_repays_in_frames": result["coherent_order"]["frames_to_repay"],
        "upload_step_mib": result["uploads"]["largest_step_within_half_a_frame_mib"],
        "hardware_trial_filters": result["hardware_trial"]["pays"] if result["hardware_trial"] else None,
    }
    return result


def table(results: dict) -> list[str]:
    lines = [
        "| faces | first exact draw GPU / wall ms | exact GPU / wall ms | filtered still / moving wall ms "
        "(pass ms) | stand-in GPU ms (make s) | sort s (repays in frames) | upload step ms at "
        + " / ".join(f"{m}" for m in UPLOAD_STEPS_MIB)
        + " MiB (mesh MB) | decisions |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results["meshes"]:
        e, f, c, d = r["exact"], r["filter"], r["coherent_order"], r["decisions"]
        s = r.get("stand_in")
        steps = " / ".join(f"{r['uploads']['by_step_mib'][m]['median_step_ms']:.1f}" for m in UPLOAD_STEPS_MIB)
        filt = (
            f"{f['still']['wall_ms']:.1f} / {f['moving']['wall_ms']:.1f} ({f['pass_ms']:.1f})"
            if f["applies"]
            else "not filtered at this size"
        )
        repay = f"{c['frames_to_repay']:.0f}" if c["frames_to_repay"] else "never"
        decided = ", ".join(f"{k}={v:.0f}" if isinstance(v, float) else f"{k}={v}" for k, v in d.items())
        lines.append(
            f"| {r['faces']:,} | {e['first_gpu_ms']:.1f} / {e['first_wall_ms']:.1f} | "
            f"{e['gpu_ms']:.2f} / {e['wall_ms']:.1f} | {filt} | "
            + (f"{s['gpu_ms']:.2f} ({s['simplify_s']:.1f})" if s else "-")
            + f" | {c['sort_and_upload_s']:.2f} ({repay}) | {steps} ({r['uploads']['total_bytes'] / 1e6:.0f}) "
            f"| {decided} |"
        )
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--faces", default="1M,4M,16M", help="face counts, e.g. 1M,4M,16M or 65k")
    parser.add_argument("--size", default="1280x800", help="frame size WxH (the viewer's window)")
    parser.add_argument("--frames", type=int, default=5, help="timed frames per median")
    parser.add_argument("--no-stand-ins", action="store_true", help="skip making stand-ins (slow at 16M)")
    parser.add_argument("--out", default="policy.json", help="the JSON results file")
    args = parser.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    with HeadlessRenderer() as probe:
        chosen = choose_policy(probe.ctx)
        results = {
            "renderer": describe_renderer(probe.ctx),
            "policy": chosen.name,
            "frame_budget_ms": chosen.frame_budget_ms,
            "size": list(size),
            "machine": {"cores": os.cpu_count(), "load_average": os.getloadavg()[0]},
            "policy_fields": {k: v for k, v in asdict(chosen).items() if not isinstance(v, tuple)},
            "meshes": [],
        }
    for text in args.faces.split(","):
        print(f"measure_policy: {text} faces ...", file=sys.stderr, flush=True)
        results["meshes"].append(measure(face_count(text), size, args.frames, not args.no_stand_ins))
    atomic_write_text(args.out, json.dumps(results, indent=1, default=float), "the results")
    print(
        f"renderer: {results['renderer']}; policy chosen: {results['policy']}; frame {size[0]}x{size[1]}, "
        f"budget {results['frame_budget_ms']:.1f} ms"
    )
    print("\n".join(table(results)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
