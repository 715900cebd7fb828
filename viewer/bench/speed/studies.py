"""The speed studies: headless throughput against the Python peers (pyrender, polyscope),
Python's overhead, where a frame's time goes, start-up, what each speed-up is worth, scaling.

    python -m viewer bench --study speed [--quick] [--out DIR]   # all six, ~9 minutes on 2 cores
    python -m viewer bench --study peers|overhead|breakdown|render-startup|ablation|scaling [--quick]
    python -m viewer.bench.speed.studies --help                          # the same, with every option

The peers are never project dependencies: they live in a virtual environment of their own
and run in worker subprocesses (viewer/bench/speed/peer_worker.py, run by path under the peers'
interpreter; one per peer, each keeping its own EGL context):

    python -m venv /tmp/peers-venv
    /tmp/peers-venv/bin/pip install pyrender polyscope numpy
    mkdir /tmp/base && git archive 94ea27f | tar -x -C /tmp/base
    python -m viewer.bench.speed.studies --baseline /tmp/base   # + the code before, in the same rounds

Studies: peers (the table), overhead (Python per frame), breakdown (where a frame's time
goes), startup (`python -m viewer render`, whole process), ablation (each speed-up switched
off in turn), scaling (triangles, pixels, lights; forward, deferred and the constant-colour
floor). Options: --peers-python PATH (default: $PEERS_PYTHON or /tmp/peers-venv/bin/python;
"none": ours alone), --out DIR (default bench-results/speed; `python -m viewer bench` writes
into its --out DIR/speed): peers.md and peers.csv (the table), studies.md (the other studies)
and speed.json (everything).

What is timed is one frame plus its readback into a NumPy array, per call, with
``time.perf_counter``; each configuration is run in rounds in which our renderer and the
peers take turns (the order rotating per round), so load from other processes on the
machine falls on all of them alike. Reported: the median ms per frame, and ratios
peer / ours from the same run. Every renderer draws the same mesh arrays (positions,
normals, triangles) from the same camera; the covered fraction of pixels is printed per
renderer as a check that they frame the same image.

What each renderer computes (not identical; docs/speed.md says so beside the tables):
- ours: per-fragment Blinn-Phong, point lights with 1/d^2 attenuation, float32 RGBA target
  and float32 readback (the project's contract), 1 sample per pixel; "ours 4x" is the same
  with 4x MSAA (what pyrender always does).
- pyrender: per-fragment metallic-roughness PBR, point lights 1/d^2, 4x MSAA (fixed in
  pyrender), RGB uint8 + float depth readback. Its limit of 4 lights of each type
  (pyrender.constants.MAX_N_LIGHTS) is raised to 16 here, or it would shade 4 of the 16.
- polyscope: its default surface shading (a material "matcap": no lights at all, so the
  1- and 16-light rows draw the same thing), RGBA uint8 readback, no anti-aliasing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from ... import resources
from ..results import write_text
from .peers import DEFAULT_PEERS_PYTHON, OurRenderer, peers_table, run_rounds, study_peers
from .workload import bench_meshes, light_ring, machine_line, median_ms, our_scene

WORKLOAD = os.path.join(os.path.dirname(os.path.abspath(__file__)), "workload.py")
# The folder that holds the viewer package (a checkout, or site-packages when installed).
PACKAGE_PARENT = os.path.dirname(os.path.dirname(os.path.dirname(WORKLOAD)))
STUDIES = ("peers", "overhead", "breakdown", "startup", "ablation", "scaling")


def _pythonpath(root: str) -> dict:
    """The environment with ``root`` first on PYTHONPATH (so ``import viewer`` finds root's)."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (root, os.environ.get("PYTHONPATH")))))


def study_ablation(args) -> list[str]:
    """What each change is worth: our renderer with all of them, and with one switched off
    at a time (culling, triangle order, deferred shading), then with all three off; same
    rounds, 512², the peers' two meshes."""
    variants = [
        OurRenderer(name="all"),
        OurRenderer(name="no culling", cull=False),
        OurRenderer(name="no reorder", reorder=False),
        OurRenderer(name="forward only", deferred=False),
        OurRenderer(name="none", cull=False, reorder=False, deferred=False),
    ]
    try:
        rows = run_rounds(variants, bench_meshes(args.tiny), args.lights, [args.scale_size], args)
    finally:
        for r in variants:
            r.close()
    names = [r.name for r in variants]
    lines = ["| mesh | lights | size | " + " | ".join(f"{n} ms" for n in names) + " |", "|" + "---|" * (3 + len(names))]
    for row in rows:
        med = row["median_ms"]
        lines.append(
            f"| {row['mesh']} | {row['lights']} | {row['size']}² | " + " | ".join(f"{med[n]:.1f}" for n in names) + " |"
        )
    return lines


def study_overhead(args) -> list[str]:
    """Python's share of a frame with 16 lights: the per-frame preparation alone (program
    lookup, matrices, the packed uniform block), and whole render() calls of a 20-triangle
    mesh into 1x1 pixels, where the GL work is next to nothing (forward: one pass; deferred:
    G-buffer pass plus lighting pass)."""
    import numpy as np

    from viewer.features import derive_features
    from viewer.mesh import meshes
    from viewer.renderer import HeadlessRenderer

    scene = our_scene(meshes.load_mesh("builtin:icosphere0", "."), "icosphere0", light_ring(16))
    features = derive_features(scene)
    out = np.empty((1, 1, 4), np.float32)
    count = 5 if args.tiny else 50 if args.quick else 300
    with HeadlessRenderer() as r:
        results = {}
        for mode in (False, True):
            with r.renderer.using(deferred=mode):
                r.render(scene, size=(1, 1), features=features, out=out)
                results[mode] = median_ms(lambda: r.render(scene, size=(1, 1), features=features, out=out), count)
        prepare = median_ms(lambda: r.renderer.prepare(scene, (512, 512), features, None, True), count)
        derive = median_ms(lambda: derive_features(scene), count)
    lines = [
        f"16 point lights, one object, per frame (median of {count}):",
        f"- Renderer.prepare (program lookup, matrices, lights and materials packed into the uniform "
        f"block): {prepare:.3f} ms",
        f"- whole HeadlessRenderer.render, 20 triangles into 1x1 pixels, forward: {results[False]:.3f} ms; "
        f"deferred: {results[True]:.3f} ms",
        f"- derive_features (when render() is not given features): {derive:.3f} ms",
    ]
    if args.baseline:
        # workload.py by path: the package on this PYTHONPATH is the baseline's, without it
        code = (
            "import importlib.util, numpy as np; "  # noqa: UP031 (a code template: % keeps it plain)
            "spec = importlib.util.spec_from_file_location('bench_workload', %r); "
            "w = importlib.util.module_from_spec(spec); spec.loader.exec_module(w); "
            # the baseline may be from before the rooms (issue 26): viewer.meshes then (old layout)
            "meshes = importlib.import_module('viewer.mesh.meshes' if importlib.util.find_spec('viewer.mesh') "
            "else 'viewer.meshes'); "  # (old layout)
            "from viewer.features import derive_features; from viewer.renderer import HeadlessRenderer; "
            "s = w.our_scene(meshes.load_mesh('builtin:icosphere0', '.'), 'icosphere0', w.light_ring(16)); "
            "f = derive_features(s); o = np.empty((1, 1, 4), np.float32); r = HeadlessRenderer(); "
            "print(w.median_ms(lambda: r.render(s, size=(1, 1), features=f, out=o), %d))"
        ) % (WORKLOAD, count)
        res = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=True,
            env=dict(os.environ, PYTHONPATH=os.path.abspath(args.baseline)),
        )
        lines.append(
            f"- the same whole render() call with the baseline ({args.baseline}): "
            f"{float(res.stdout.split()[-1]):.3f} ms"
        )
    return lines


def study_breakdown(args) -> list[str]:
    """Where one frame's time goes (icosphere5, the peers' camera, forward and deferred at
    1 and 16 lights): the CPU preparation, the GL's clear and float32 readback (no format
    conversion: the float32 RGBA target is read straight into the preallocated array), the
    vertex and triangle work (the same frame into 8x8 pixels), the floor (constant colour at
    full size) and the lighting above it."""
    import numpy as np

    from viewer.features import derive_features
    from viewer.renderer import HeadlessRenderer

    size = args.scale_size
    mesh = bench_meshes(args.tiny)
    mesh_name, mesh = next(iter(mesh.items()))
    count = args.frames * args.rounds
    lines = [
        f"| {mesh_name}, {size}² | lights | frame ms | Python prepare | clear + readback | geometry (8x8 frame) "
        f"| floor (flat, full size) | lighting = frame - floor |",
        "|---|---|---|---|---|---|---|---|",
    ]
    with HeadlessRenderer() as r:
        out = np.empty((size, size, 4), np.float32)
        small = np.empty((8, 8, 4), np.float32)
        draw, _ = r.target((size, size), 1)

        def clear_read():
            draw.use()
            draw.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            draw.read_into(out, components=4, dtype="f4")

        for n in args.lights:
            scene = our_scene(mesh, mesh_name, light_ring(n))
            features = derive_features(scene)
            for mode in ("forward", "deferred"):
                with r.renderer.using(deferred=mode == "deferred"):
                    frame = median_ms(lambda: r.render(scene, size=(size, size), features=features, out=out), count)  # noqa: B023 (called at once)
                    prep = median_ms(lambda: r.renderer.prepare(scene, (size, size), features, None, True), count)  # noqa: B023 (called at once)
                    fixed = median_ms(clear_read, count)
                    geometry = median_ms(lambda: r.render(scene, size=(8, 8), features=features, out=small), count)  # noqa: B023 (called at once)
                    floor = median_ms(
                        lambda scene=scene, features=features: r.render(
                            scene, size=(size, size), features=features, out=out, program="flat"
                        ),
                        count,
                    )
                lines.append(
                    f"| {mode} | {n} | {frame:.2f} | {prep:.3f} | {fixed:.2f} | {geometry:.2f} | "
                    f"{floor:.2f} | {frame - floor:.2f} |"
                )
    return lines


def study_startup(args) -> list[str]:
    """`python -m viewer render` of the default scene, whole process, median of N runs."""
    out = os.path.join(tempfile.mkdtemp(prefix="startup-"), "default.png")
    runs = 1 if args.tiny else 3 if args.quick else 7
    # (the folder holding the package, its default scene) for ours, and for the baseline checkout
    roots = {"ours": (PACKAGE_PARENT, resources.asset_path("scenes", "default.toml"))}
    if args.baseline:
        base = os.path.abspath(args.baseline)
        roots["baseline"] = (base, os.path.join(base, "assets", "scenes", "default.toml"))
    times = {name: [] for name in roots}
    for _ in range(runs):  # alternating, when there is a baseline
        for name, (root, scene) in roots.items():
            t = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "viewer", "render", scene, "-o", out],
                check=True,
                env=_pythonpath(root),
                cwd=root,
            )
            times[name].append(time.perf_counter() - t)
    bare = []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        bare.append(time.perf_counter() - t)
    phases = _startup_phases()
    lines = [
        f"python -m viewer render default.toml -o default.png ({name}): median {statistics.median(t):.3f} s "
        f"(min {min(t):.3f}, n={runs})"
        for name, t in times.items()
    ]
    return lines + [
        f"a bare `python -c pass`: {statistics.median(bare):.3f} s",
        "in-process phases: " + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in phases.items()),
    ]


def _startup_phases() -> dict[str, float]:
    code = r"""
import json, time
t0 = time.perf_counter()
import numpy
t1 = time.perf_counter()
import viewer.cli, viewer.scene
from viewer.io.scene_load import load_scene
scene = load_scene(%r)
t2 = time.perf_counter()
import moderngl
from viewer.renderer import HeadlessRenderer
t3 = time.perf_counter()
r = HeadlessRenderer()
t4 = time.perf_counter()
from viewer.features import derive_features
img = r.render(scene, features=derive_features(scene))
t5 = time.perf_counter()
from viewer.io.images import write_png
write_png(%r, img)
t6 = time.perf_counter()
print(json.dumps({"import numpy": t1 - t0, "load scene (+ meshes)": t2 - t1, "import moderngl + renderer": t3 - t2,
                  "EGL context": t4 - t3, "first frame (compile + upload + draw)": t5 - t4, "PNG": t6 - t5}))
""" % (resources.asset_path("scenes", "default.toml"), os.path.join(tempfile.mkdtemp(), "x.png"))  # noqa: UP031 (a code template: % keeps it plain)
    res = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True, env=_pythonpath(PACKAGE_PARENT)
    )
    return json.loads(res.stdout)


def study_scaling(args) -> list[str]:
    """Frame time against triangles, pixels and lights: forward shading, deferred shading
    (forced; "auto" picks between them, see RenderPolicy.deferred_rules), and the floor:
    the same geometry with the constant-colour program (shaders/flat.*). Shaded minus floor
    is the lighting's cost."""
    import numpy as np

    from viewer.features import derive_features
    from viewer.mesh import meshes
    from viewer.renderer import HeadlessRenderer

    count = args.frames
    lines = []
    with HeadlessRenderer() as r:

        def timed(scene, size, mode):
            features = derive_features(scene)
            out = np.empty((size, size, 4), np.float32)
            program = "flat" if mode == "floor" else "mesh"
            with r.renderer.using(deferred=mode == "deferred"):
                return median_ms(
                    lambda: r.render(scene, size=(size, size), features=features, out=out, program=program), count
                )

        def row(label, scene, size):  # the three modes in turn, for args.rounds rounds
            times = {mode: [] for mode in ("forward", "deferred", "floor")}
            for _ in range(args.rounds):
                for mode in times:
                    times[mode].append(timed(scene, size, mode))
            fwd, dfr, flo = (statistics.median(times[m]) for m in ("forward", "deferred", "floor"))
            return f"| {label} | {fwd:.2f} | {dfr:.2f} | {flo:.2f} | {fwd - flo:.2f} |"

        head = " | forward ms | deferred ms | floor ms | forward - floor |"
        rule = "|---|---|---|---|---|"
        subdivisions = (1, 2) if args.tiny else (2, 3, 4) if args.quick else (2, 3, 4, 5, 6, 7)
        lines += [f"| triangles (icosphere, {args.scale_size}², 1 light)" + head, rule]
        for k in subdivisions:
            mesh = meshes.load_mesh(f"builtin:icosphere{k}", ".")
            lines.append(row(f"{mesh.face_count:,}", our_scene(mesh, "icosphere", light_ring(1)), args.scale_size))
        mesh = meshes.load_mesh("builtin:icosphere2" if args.tiny else "builtin:icosphere5", ".")
        lines += ["", f"| pixels ({mesh.name[8:]}, 1 light)" + head, rule]
        for size in (16, 32) if args.tiny else (128, 256, 512) if args.quick else (128, 256, 512, 1024, 2048):
            lines.append(row(f"{size}² = {size * size:,}", our_scene(mesh, "icosphere", light_ring(1)), size))
        lines += ["", f"| lights ({mesh.name[8:]}, {args.scale_size}²)" + head, rule]
        for n in (1, 2) if args.tiny else (1, 4, 16) if args.quick else (1, 2, 4, 8, 16):
            lines.append(row(str(n), our_scene(mesh, "icosphere", light_ring(n)), args.scale_size))
        if not args.tiny:
            torus = bench_meshes()["torus164k"]
            lines += ["", f"| lights (torus164k, {args.scale_size}²)" + head, rule]
            for n in (1, 4, 16) if args.quick else (1, 2, 4, 8, 16):
                lines.append(row(str(n), our_scene(torus, "torus164k", light_ring(n)), args.scale_size))
    return lines


# --- main ----------------------------------------------------------------------------------------


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="256 and 512 only, fewer frames")
    p.add_argument("--study", default="all", choices=("all",) + STUDIES)
    p.add_argument("--peers-python", default=os.environ.get("PEERS_PYTHON", DEFAULT_PEERS_PYTHON))
    p.add_argument("--out", default=os.path.join("bench-results", "speed"))
    p.add_argument("--sizes", type=int, nargs="+")
    p.add_argument("--lights", type=int, nargs="+", default=[1, 16])
    p.add_argument("--rounds", type=int)
    p.add_argument("--frames", type=int, help="frames per renderer per round")
    p.add_argument("--tiny", action="store_true", help="tiny meshes (for the test)")
    p.add_argument(
        "--baseline",
        help="a checkout of this project (e.g. `git archive 94ea27f | tar -x -C DIR`): "
        "its renderer runs as a column 'before', in the same rounds",
    )
    args = p.parse_args(argv)
    if args.peers_python in ("none", ""):
        args.peers_python = None
    args.sizes = args.sizes or ([256, 512] if args.quick else [256, 512, 1024])
    args.rounds = args.rounds or (2 if args.quick else 3)
    args.frames = args.frames or (3 if args.quick else 5)
    args.scale_size = 512 if not args.tiny else args.sizes[0]
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    header = machine_line()
    print(header, flush=True)
    results = {"machine": header, "args": vars(args)}
    if args.study in ("all", "peers"):
        peers = study_peers(args, bench_meshes(args.tiny))
        results["peers"] = peers
        table = peers_table(peers)
        versions = ", ".join(f"{k} {v}" for k, v in peers["peer_versions"].items())
        write_text(
            os.path.join(args.out, "peers.md"),
            f"{header}\npeers: {versions or 'none'}; median of {args.rounds} rounds x {args.frames} frames\n\n" + table,
        )
        csv_lines = ["mesh,faces,lights,size,renderer,median_ms,frames,coverage"]
        for row in peers["rows"]:
            for name, ms in row["median_ms"].items():
                csv_lines.append(
                    f"{row['mesh']},{row['faces']},{row['lights']},{row['size']},{name},{ms:.3f},"
                    f"{row['n'][name]},{row['coverage'].get(name, float('nan')):.4f}"
                )
        write_text(os.path.join(args.out, "peers.csv"), "\n".join(csv_lines) + "\n")
        print(table)
    studies = []
    for name, fn in (
        ("overhead", study_overhead),
        ("breakdown", study_breakdown),
        ("startup", study_startup),
        ("ablation", study_ablation),
        ("scaling", study_scaling),
    ):
        if args.study in ("all", name):
            lines = fn(args)
            results[name] = lines
            studies += [f"## {name}", ""] + lines + [""]
            print("\n".join(lines), flush=True)
    if studies:
        write_text(os.path.join(args.out, "studies.md"), header + "\n\n" + "\n".join(studies))
    write_text(os.path.join(args.out, "speed.json"), json.dumps(results, indent=1))
    return 0


def _registered(study: str):
    def run(quick: bool, out_dir: str) -> int:
        return main(["--study", study, "--out", os.path.join(out_dir, "speed")] + (["--quick"] if quick else []))

    run.__doc__ = f"``python -m viewer bench --study {study}``: into OUT_DIR/speed (see the module docstring)."
    return run


# `python -m viewer bench --study NAME` (viewer/bench/__init__.py registers these)
run_all = _registered("all")
run_peers, run_overhead, run_breakdown, run_startup, run_ablation, run_scaling = (_registered(s) for s in STUDIES)


if __name__ == "__main__":
    sys.exit(main())
