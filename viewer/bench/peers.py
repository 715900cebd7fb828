"""Headless throughput against the Python peers (pyrender, polyscope), start-up and scaling.

The peers are never project dependencies: they live in a separate virtual environment and
run in worker subprocesses of this script (one per peer, each keeping its own EGL context):

    python -m venv /tmp/peers-venv
    /tmp/peers-venv/bin/pip install pyrender polyscope numpy
    PYTHONPATH=$PWD python bench/peers.py                  # everything, about 9 minutes on 2 cores
    PYTHONPATH=$PWD python bench/peers.py --quick          # 256² and 512², fewer frames
    PYTHONPATH=$PWD python bench/peers.py --study peers    # one study (see below)
    mkdir /tmp/base && git archive 94ea27f | tar -x -C /tmp/base
    PYTHONPATH=$PWD python bench/peers.py --baseline /tmp/base   # + the code before, in the same rounds

Studies: peers (the table), overhead (Python per frame), breakdown (where a frame's time
goes), startup (`python -m viewer render`, whole process), ablation (each speed-up switched
off in turn), scaling (triangles, pixels, lights; forward, deferred and the constant-colour
floor). Options: --peers-python PATH (default: $PEERS_PYTHON or /tmp/peers-venv/bin/python;
"none": ours alone), --out DIR (default bench-results/peers): peers.md and peers.csv (the
table), studies.md (the other studies) and results.json (everything).

What is timed is one frame plus its readback into a NumPy array, per call, with
``time.perf_counter``; each configuration is run in rounds in which our renderer and the
peers take turns (the order rotating per round), so load from other processes on the
machine falls on all of them alike. Reported: the median ms per frame, and ratios
peer / ours from the same run. Every renderer draws the same mesh arrays (positions,
normals, triangles) from the same camera; the covered fraction of pixels is printed per
renderer as a check that they frame the same image.

What each renderer computes (not identical, stated in the README):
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
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_PEERS_PYTHON = "/tmp/peers-venv/bin/python"
PEERS = ("pyrender", "polyscope")
FOV_Y = 40.0


# --- the work: meshes, lights, camera (shared by every renderer) -----------------------------


def bench_meshes(quick_mesh: bool = False):
    """name -> viewer Mesh. The icosphere has 20,480 faces; the torus 512 x 160 x 2 = 163,840.

    viewer.meshes.torus winds its triangles clockwise seen from outside (front faces inward;
    two-sided lighting hides that); the benchmark's torus is wound the usual way round, as
    the peers expect (pyrender culls back faces)."""
    from viewer import meshes

    if quick_mesh:  # the test: tiny meshes, same code paths
        return {"icosphere2": meshes.load_mesh("builtin:icosphere2", ".")}
    positions, faces = meshes.torus(rings=512, sides=160)
    return {
        "icosphere5": meshes.load_mesh("builtin:icosphere5", "."),
        "torus164k": meshes.build_mesh(positions, faces[:, ::-1], name="torus164k"),
    }


def camera_for(mesh_name: str) -> dict:
    if mesh_name.startswith("torus"):
        return {"eye": [0.0, 2.2, 2.6], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    return {"eye": [0.0, 0.0, 3.2], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}


def light_ring(count: int) -> list[dict]:
    """``count`` white point lights on a ring above and in front of the mesh, total radiance
    at the mesh about that of one light of intensity 12 at distance ~3.5 (1/d^2 falloff)."""
    lights = []
    for i in range(count):
        a = 2.0 * math.pi * i / count + 0.6
        lights.append({"position": [3.0 * math.cos(a), 2.0, 1.5 + 2.0 * math.sin(a)],
                       "color": [1.0, 1.0, 1.0], "intensity": 12.0 / count})
    return lights


def our_scene(mesh, mesh_name: str, lights: list[dict], camera: dict | None = None):
    import viewer

    scene = viewer.scene_from_dict({
        "render": {"specular": "blinn", "shading": "fragment"},
        "camera": dict(camera or camera_for(mesh_name), fov_y=FOV_Y, near=0.1, far=100.0),
        "ambient": {"color": 0.03},
        "lights": [{"type": "point", "position": l["position"], "color": l["color"], "intensity": l["intensity"],
                    "attenuation": "physical"} for l in lights],
        "objects": [{"mesh": "builtin:icosphere0", "material": {"ka": 1.0, "kd": [0.8, 0.6, 0.4], "ks": 0.4,
                                                                  "shininess": 32.0}}],
    })
    scene.objects[0].geometry = mesh
    return scene


# --- timing ours ---------------------------------------------------------------------------


class OurRenderer:
    """Our HeadlessRenderer with a preallocated readback array per size."""

    def __init__(self, samples: int = 1, name: str | None = None, cull: bool = True, reorder: bool = True,
                 deferred="auto"):
        from viewer.renderer import HeadlessRenderer

        self.samples = samples
        self.name = name or ("ours" if samples == 1 else f"ours {samples}x")
        self.renderer = HeadlessRenderer()
        self.renderer.renderer.cull_closed_back_faces = cull
        self.renderer.renderer.reorder_meshes = reorder
        self.renderer.renderer.deferred = deferred
        self.scene = None
        self.out = None

    def setup(self, mesh, mesh_name, size, lights):
        import numpy as np

        from viewer.features import derive_features

        self.scene = our_scene(mesh, mesh_name, lights)
        self.features = derive_features(self.scene)
        self.size = (size, size)
        self.out = np.empty((size, size, 4), dtype=np.float32)

    def frames(self, count: int) -> list[float]:
        times = []
        render, scene, size, features, out = self.renderer.render, self.scene, self.size, self.features, self.out
        for _ in range(count):
            t = time.perf_counter()
            render(scene, size=size, features=features, samples=self.samples, out=out)
            times.append((time.perf_counter() - t) * 1e3)
        return times

    def coverage(self) -> float:
        return float((self.out[..., 3] > 0).mean())

    def close(self):
        self.renderer.release()


# --- the peers, in their own interpreter ------------------------------------------------------


class PeerProcess:
    """A worker (this file with --worker NAME) under the peers' Python, spoken to in JSON lines."""

    def __init__(self, name: str, python: str, mesh_files: dict[str, str], kind: str | None = None,
                 pythonpath: str | None = None):
        self.name = name
        kind = kind or name
        self.mesh_files = mesh_files
        env = dict(os.environ)
        env.pop("PYTHONPATH", None)  # a peer needs neither the project nor its dependencies
        if pythonpath:
            env["PYTHONPATH"] = os.path.abspath(pythonpath)
        if kind == "pyrender":
            env["PYOPENGL_PLATFORM"] = "egl"
        # In a scratch folder: polyscope (imgui) writes an imgui.ini into the working directory.
        self.scratch = tempfile.mkdtemp(prefix=f"{name}-worker-")
        self.proc = subprocess.Popen([python, os.path.abspath(__file__), "--worker", kind],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, env=env, cwd=self.scratch)
        self.version = self._call({"cmd": "hello"})["version"]

    def _call(self, message: dict) -> dict:
        try:
            self.proc.stdin.write(json.dumps(message) + "\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except (BrokenPipeError, OSError):
            line = ""
        if not line:
            err = self.proc.stderr.read() if self.proc.poll() is not None else ""
            last = " | ".join(err.strip().splitlines()[-3:]) or f"exit status {self.proc.poll()}"
            raise RuntimeError(f"{self.name} worker died: {last}")
        reply = json.loads(line)
        if not reply.get("ok"):
            raise RuntimeError(f"{self.name}: {reply.get('error')}")
        return reply

    def setup(self, mesh, mesh_name, size, lights):
        self._call({"cmd": "setup", "mesh": self.mesh_files[mesh_name], "camera": camera_for(mesh_name),
                    "fov_y": FOV_Y, "size": size, "lights": lights})

    def frames(self, count: int) -> list[float]:
        reply = self._call({"cmd": "frames", "count": count})
        self._coverage = reply["coverage"]
        return reply["times_ms"]

    def coverage(self) -> float:
        return self._coverage

    def close(self):
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except Exception:  # a hung worker: this script started it, so it ends it
            self.proc.kill()
            self.proc.wait()


def _worker_pyrender():
    import numpy as np
    import pyrender
    import pyrender.renderer

    # pyrender shades at most MAX_N_LIGHTS (4) point lights, the closest ones; same work = all 16.
    pyrender.renderer.MAX_N_LIGHTS = 16
    state = {}

    def setup(msg):
        data = np.load(msg["mesh"])
        material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[0.8, 0.6, 0.4, 1.0], metallicFactor=0.0,
                                                      roughnessFactor=0.5)
        primitive = pyrender.Primitive(positions=data["positions"].astype(np.float32),
                                       normals=data["normals"].astype(np.float32),
                                       indices=data["indices"].astype(np.uint32), material=material)
        scene = pyrender.Scene(ambient_light=[0.03, 0.03, 0.03], bg_color=[0.0, 0.0, 0.0, 0.0])
        scene.add(pyrender.Mesh([primitive]))
        cam = msg["camera"]
        scene.add(pyrender.PerspectiveCamera(yfov=math.radians(msg["fov_y"]), aspectRatio=1.0, znear=0.1, zfar=100.0),
                  pose=np.linalg.inv(_look_at(cam["eye"], cam["target"], cam["up"])))
        for light in msg["lights"]:
            pose = np.eye(4)
            pose[:3, 3] = light["position"]
            scene.add(pyrender.PointLight(color=light["color"], intensity=light["intensity"]), pose=pose)
        size = msg["size"]
        if "renderer" not in state:
            state["renderer"] = pyrender.OffscreenRenderer(size, size)
        state["renderer"].viewport_width = state["renderer"].viewport_height = size
        state["scene"] = scene

    def frame():
        color, depth = state["renderer"].render(state["scene"])
        state["last"] = depth
        return color

    def coverage():
        return float((state["last"] > 0).mean())

    return pyrender.__version__, setup, frame, coverage


def _worker_polyscope():
    import numpy as np
    import polyscope as ps

    ps.set_allow_headless_backends(True)
    ps.init("openGL3_egl")
    ps.set_ground_plane_mode("none")
    ps.set_automatically_compute_scene_extents(False)
    state = {}

    def setup(msg):
        data = np.load(msg["mesh"])
        ps.remove_all_structures()
        ps.register_surface_mesh("mesh", data["positions"], data["indices"], smooth_shade=True,
                                 color=(0.8, 0.6, 0.4))
        size = msg["size"]
        ps.set_window_size(size, size)
        ps.set_length_scale(2.0)
        ps.set_bounding_box((-1.5, -1.5, -1.5), (1.5, 1.5, 1.5))
        cam = msg["camera"]
        look = np.subtract(cam["target"], cam["eye"])
        ps.set_view_camera_parameters(ps.CameraParameters(
            ps.CameraIntrinsics(fov_vertical_deg=msg["fov_y"], aspect=1.0),
            ps.CameraExtrinsics(root=cam["eye"], look_dir=look, up_dir=cam["up"])))

    def frame():
        image = ps.screenshot_to_buffer(transparent_bg=True)  # (H, W, 4) uint8, alpha = coverage
        state["last"] = image
        return image

    def coverage():
        return float((state["last"][..., 3] > 0).mean())

    import importlib.metadata

    return importlib.metadata.version("polyscope"), setup, frame, coverage


def _worker_viewer():
    """Our renderer from whatever checkout is on PYTHONPATH (--baseline: the code before)."""
    import numpy as np

    import viewer
    from viewer.features import derive_features
    from viewer.meshes import Mesh
    from viewer.renderer import HeadlessRenderer

    renderer = HeadlessRenderer()
    state = {}

    def setup(msg):
        data = np.load(msg["mesh"])
        mesh = Mesh(data["positions"], data["normals"], data["indices"], "bench")
        scene = our_scene(mesh, "bench", msg["lights"], msg["camera"])
        size = msg["size"]
        state.update(scene=scene, features=derive_features(scene), size=(size, size),
                     out=np.empty((size, size, 4), np.float32))

    def frame():
        return renderer.render(state["scene"], size=state["size"], features=state["features"], out=state["out"])

    def coverage():
        return float((state["out"][..., 3] > 0).mean())

    return f"{viewer.__version__} from {os.path.dirname(os.path.dirname(viewer.__file__))}", setup, frame, coverage


def _look_at(eye, target, up):
    # viewer.transforms.look_at, copied: the workers run under the peers' Python without the project.
    import numpy as np

    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def run_worker(name: str) -> int:
    """Serve one peer: JSON lines in on stdin, JSON lines out on the original stdout.

    The libraries print to stdout from C, so file descriptor 1 is pointed at stderr
    and replies go to a duplicate of the original stdout."""
    replies = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr

    def reply(**fields):
        replies.write(json.dumps(fields) + "\n")

    try:
        version, setup, frame, coverage = {"pyrender": _worker_pyrender, "polyscope": _worker_polyscope,
                                           "viewer": _worker_viewer}[name]()
    except Exception as exc:
        for line in sys.stdin:  # answer the hello with the reason, then stop
            reply(ok=False, error=f"{type(exc).__name__}: {exc}")
            return 1
        return 1
    for line in sys.stdin:
        msg = json.loads(line)
        try:
            if msg["cmd"] == "hello":
                reply(ok=True, version=version)
            elif msg["cmd"] == "setup":
                setup(msg)
                frame()  # warm-up: shader compiles and buffer uploads are not timed
                reply(ok=True)
            elif msg["cmd"] == "frames":
                times = []
                for _ in range(msg["count"]):
                    t = time.perf_counter()
                    frame()
                    times.append((time.perf_counter() - t) * 1e3)
                reply(ok=True, times_ms=times, coverage=coverage())
        except Exception as exc:
            reply(ok=False, error=f"{type(exc).__name__}: {exc}")
    return 0


# --- the peers study -------------------------------------------------------------------------


def start_peers(python: str | None, mesh_files: dict[str, str]):
    """(running peers, {name: why not}) for the peers that could be started."""
    running, missing = [], {}
    for name in PEERS:
        if python is None:
            missing[name] = "not run (--peers-python none)"
            continue
        if not os.path.exists(python):
            missing[name] = f"not installed: {python} does not exist (see the set-up lines at the top of bench/peers.py)"
            continue
        try:
            running.append(PeerProcess(name, python, mesh_files))
        except RuntimeError as exc:
            missing[name] = " ".join(str(exc).split())
    return running, missing


def study_peers(args, mesh_dict) -> dict:
    import numpy as np

    tmp = tempfile.mkdtemp(prefix="peers-bench-")
    mesh_files = {}
    for name, mesh in mesh_dict.items():
        path = os.path.join(tmp, f"{name}.npz")
        np.savez(path, positions=mesh.positions, normals=mesh.normals, indices=mesh.indices)
        mesh_files[name] = path
    peers, missing = start_peers(args.peers_python, mesh_files)
    if args.baseline:
        peers.append(PeerProcess("before", sys.executable, mesh_files, kind="viewer", pythonpath=args.baseline))
    renderers = [OurRenderer(1), OurRenderer(4)] + peers
    try:
        rows = run_rounds(renderers, mesh_dict, args.lights, args.sizes, args)
    finally:
        versions = {p.name: p.version for p in peers}
        for r in renderers:
            r.close()
    return {"rows": rows, "missing": missing, "peer_versions": versions}


def run_rounds(renderers, mesh_dict, light_counts, sizes, args) -> list[dict]:
    """Per configuration: set every renderer up, then ``args.rounds`` rounds in which each
    renders ``args.frames`` frames in turn (the order rotating); medians per renderer."""
    rows = []
    for mesh_name, mesh in mesh_dict.items():
        for n_lights in light_counts:
            lights = light_ring(n_lights)
            for size in sizes:
                times = {r.name: [] for r in renderers}
                coverage = {}
                failed = {}
                active = list(renderers)
                for r in list(active):
                    try:
                        r.setup(mesh, mesh_name, size, lights)
                        r.frames(1)  # warm-up
                    except RuntimeError as exc:
                        failed[r.name] = str(exc)
                        active.remove(r)
                for k in range(args.rounds):
                    order = active[k % len(active):] + active[:k % len(active)]
                    for r in order:
                        times[r.name] += r.frames(args.frames)
                for r in active:
                    coverage[r.name] = r.coverage()
                row = {"mesh": mesh_name, "faces": mesh.face_count, "lights": n_lights, "size": size,
                       "median_ms": {n: statistics.median(t) for n, t in times.items() if t},
                       "n": {n: len(t) for n, t in times.items()}, "coverage": coverage, "failed": failed}
                rows.append(row)
                print(_row_line(row), flush=True)
    return rows


def study_ablation(args) -> list[str]:
    """What each change is worth: our renderer with all of them, and with one switched off
    at a time (culling, triangle order, deferred shading), then with all three off; same
    rounds, 512², the peers' two meshes."""
    variants = [OurRenderer(name="all"), OurRenderer(name="no culling", cull=False),
                OurRenderer(name="no reorder", reorder=False), OurRenderer(name="forward only", deferred=False),
                OurRenderer(name="none", cull=False, reorder=False, deferred=False)]
    try:
        rows = run_rounds(variants, bench_meshes(args.tiny), args.lights, [args.scale_size], args)
    finally:
        for r in variants:
            r.close()
    names = [r.name for r in variants]
    lines = [f"| mesh | lights | size | " + " | ".join(f"{n} ms" for n in names) + " |",
             "|" + "---|" * (3 + len(names))]
    for row in rows:
        med = row["median_ms"]
        lines.append(f"| {row['mesh']} | {row['lights']} | {row['size']}² | "
                     + " | ".join(f"{med[n]:.1f}" for n in names) + " |")
    return lines


def _row_line(row) -> str:
    med = row["median_ms"]
    parts = [f"{row['mesh']:>10s} {row['lights']:2d} lights {row['size']:4d}^2:"]
    for name, ms in med.items():
        ratio = f" (x{ms / med['ours']:.2f})" if name not in ("ours",) and "ours" in med else ""
        parts.append(f"{name} {ms:7.2f} ms{ratio} cov {row['coverage'].get(name, float('nan')):.3f}")
    return "  ".join(parts)


def peers_table(result: dict) -> str:
    peer_names = [p for p in PEERS if p not in result["missing"]]
    if "before" in result["peer_versions"]:
        peer_names.append("before")
    names = ["ours", "ours 4x"] + peer_names
    head = "| mesh (faces) | lights | size | " + " | ".join(f"{n} ms" for n in names)
    head += "".join(f" | {p} / ours" for p in peer_names)
    if "pyrender" in peer_names:
        head += " | pyrender / ours 4x"
    lines = [head + " |", "|" + "---|" * (head.count("|"))]
    for row in result["rows"]:
        med = row["median_ms"]
        cells = [f"{row['mesh']} ({row['faces']:,})", str(row["lights"]), f"{row['size']}²"]
        cells += [f"{med[n]:.1f}" if n in med else "failed" for n in names]
        cells += [f"{med[p] / med['ours']:.2f}" if p in med else "-" for p in peer_names]
        if "pyrender" in peer_names:
            cells.append(f"{med['pyrender'] / med['ours 4x']:.2f}" if "pyrender" in med else "-")
        lines.append("| " + " | ".join(cells) + " |")
    for name, why in result["missing"].items():
        lines.append(f"\n{name}: {why}")
    for row in result["rows"]:
        for name, why in row["failed"].items():
            lines.append(f"\n{name} failed on {row['mesh']} {row['lights']} lights {row['size']}: {why}")
    return "\n".join(lines) + "\n"


# --- overhead, start-up, scaling ----------------------------------------------------------------


def _median_ms(fn, count: int) -> float:
    fn()
    times = []
    for _ in range(count):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def study_overhead(args) -> list[str]:
    """Python's share of a frame with 16 lights: the per-frame preparation alone (program
    lookup, matrices, the packed uniform block), and whole render() calls of a 20-triangle
    mesh into 1x1 pixels, where the GL work is next to nothing (forward: one pass; deferred:
    G-buffer pass plus lighting pass)."""
    import numpy as np

    from viewer import meshes
    from viewer.features import derive_features
    from viewer.renderer import HeadlessRenderer

    scene = our_scene(meshes.load_mesh("builtin:icosphere0", "."), "icosphere0", light_ring(16))
    features = derive_features(scene)
    out = np.empty((1, 1, 4), np.float32)
    count = 5 if args.tiny else 50 if args.quick else 300
    with HeadlessRenderer() as r:
        results = {}
        for mode in (False, True):
            r.renderer.deferred = mode
            r.render(scene, size=(1, 1), features=features, out=out)
            results[mode] = _median_ms(lambda: r.render(scene, size=(1, 1), features=features, out=out), count)
        r.renderer.deferred = "auto"
        prepare = _median_ms(lambda: r.renderer.prepare(scene, (512, 512), features, None, True), count)
        derive = _median_ms(lambda: derive_features(scene), count)
    lines = [f"16 point lights, one object, per frame (median of {count}):",
             f"- Renderer.prepare (program lookup, matrices, lights and materials packed into the uniform "
             f"block): {prepare:.3f} ms",
             f"- whole HeadlessRenderer.render, 20 triangles into 1x1 pixels, forward: {results[False]:.3f} ms; "
             f"deferred: {results[True]:.3f} ms",
             f"- derive_features (when render() is not given features): {derive:.3f} ms"]
    if args.baseline:
        code = ("import sys; sys.path.insert(0, %r); import peers, numpy as np; from viewer import meshes; "
                "from viewer.features import derive_features; from viewer.renderer import HeadlessRenderer; "
                "s = peers.our_scene(meshes.load_mesh('builtin:icosphere0', '.'), 'icosphere0', peers.light_ring(16)); "
                "f = derive_features(s); o = np.empty((1, 1, 4), np.float32); r = HeadlessRenderer(); "
                "print(peers._median_ms(lambda: r.render(s, size=(1, 1), features=f, out=o), %d))") % (HERE, count)
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                             env=dict(os.environ, PYTHONPATH=os.path.abspath(args.baseline)))
        lines.append(f"- the same whole render() call with the baseline ({args.baseline}): "
                     f"{float(res.stdout.split()[-1]):.3f} ms")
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
    lines = [f"| {mesh_name}, {size}² | lights | frame ms | Python prepare | clear + readback | geometry (8x8 frame) "
             f"| floor (flat, full size) | lighting = frame - floor |", "|---|---|---|---|---|---|---|---|"]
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
                r.renderer.deferred = mode == "deferred"
                frame = _median_ms(lambda: r.render(scene, size=(size, size), features=features, out=out), count)
                prep = _median_ms(lambda: r.renderer.prepare(scene, (size, size), features, None, True), count)
                fixed = _median_ms(clear_read, count)
                geometry = _median_ms(lambda: r.render(scene, size=(8, 8), features=features, out=small), count)
                floor = _median_ms(lambda: r.render(scene, size=(size, size), features=features, out=out,
                                                    program="flat"), count)
                lines.append(f"| {mode} | {n} | {frame:.2f} | {prep:.3f} | {fixed:.2f} | {geometry:.2f} | "
                             f"{floor:.2f} | {frame - floor:.2f} |")
        r.renderer.deferred = "auto"
    return lines


def study_startup(args) -> list[str]:
    """`python -m viewer render` of the default scene, whole process, median of N runs."""
    out = os.path.join(tempfile.mkdtemp(prefix="startup-"), "default.png")
    runs = 1 if args.tiny else 3 if args.quick else 7
    roots = {"ours": ROOT} | ({"baseline": os.path.abspath(args.baseline)} if args.baseline else {})
    times = {name: [] for name in roots}
    for _ in range(runs):  # alternating, when there is a baseline
        for name, root in roots.items():
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "viewer", "render", os.path.join(root, "assets", "scenes",
                                                                                   "default.toml"), "-o", out],
                           check=True, env=dict(os.environ, PYTHONPATH=root), cwd=root)
            times[name].append(time.perf_counter() - t)
    bare = []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        bare.append(time.perf_counter() - t)
    phases = _startup_phases()
    lines = [f"python -m viewer render default.toml -o default.png ({name}): median {statistics.median(t):.3f} s "
             f"(min {min(t):.3f}, n={runs})" for name, t in times.items()]
    return lines + [f"a bare `python -c pass`: {statistics.median(bare):.3f} s",
                    "in-process phases: " + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in phases.items())]


def _startup_phases() -> dict[str, float]:
    code = r"""
import json, time
t0 = time.perf_counter()
import numpy
t1 = time.perf_counter()
import viewer.cli, viewer.scene
from viewer.scene import load_scene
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
from viewer.imageio import write_png
write_png(%r, img)
t6 = time.perf_counter()
print(json.dumps({"import numpy": t1 - t0, "load scene (+ meshes)": t2 - t1, "import moderngl + renderer": t3 - t2,
                  "EGL context": t4 - t3, "first frame (compile + upload + draw)": t5 - t4, "PNG": t6 - t5}))
""" % (os.path.join(ROOT, "assets", "scenes", "default.toml"), os.path.join(tempfile.mkdtemp(), "x.png"))
    res = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=ROOT))
    return json.loads(res.stdout)


def study_scaling(args) -> list[str]:
    """Frame time against triangles, pixels and lights: forward shading, deferred shading
    (forced; "auto" picks between them, see viewer.renderer.DEFERRED_RULES), and the floor:
    the same geometry with the constant-colour program (shaders/flat.*). Shaded minus floor
    is the lighting's cost."""
    import numpy as np

    from viewer import meshes
    from viewer.features import derive_features
    from viewer.renderer import HeadlessRenderer

    count = args.frames
    lines = []
    with HeadlessRenderer() as r:
        def timed(scene, size, mode):
            features = derive_features(scene)
            out = np.empty((size, size, 4), np.float32)
            r.renderer.deferred = mode == "deferred"
            program = "flat" if mode == "floor" else "mesh"
            try:
                return _median_ms(lambda: r.render(scene, size=(size, size), features=features, out=out,
                                                   program=program), count)
            finally:
                r.renderer.deferred = "auto"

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
        for size in ((16, 32) if args.tiny else (128, 256, 512) if args.quick else (128, 256, 512, 1024, 2048)):
            lines.append(row(f"{size}² = {size * size:,}", our_scene(mesh, "icosphere", light_ring(1)), size))
        lines += ["", f"| lights ({mesh.name[8:]}, {args.scale_size}²)" + head, rule]
        for n in ((1, 2) if args.tiny else (1, 4, 16) if args.quick else (1, 2, 4, 8, 16)):
            lines.append(row(str(n), our_scene(mesh, "icosphere", light_ring(n)), args.scale_size))
        if not args.tiny:
            torus = bench_meshes()["torus164k"]
            lines += ["", f"| lights (torus164k, {args.scale_size}²)" + head, rule]
            for n in ((1, 4, 16) if args.quick else (1, 2, 4, 8, 16)):
                lines.append(row(str(n), our_scene(torus, "torus164k", light_ring(n)), args.scale_size))
    return lines


# --- main ----------------------------------------------------------------------------------------


def machine_line() -> str:
    from viewer.context import create_headless_context

    ctx = create_headless_context()
    renderer, version = ctx.info["GL_RENDERER"], ctx.info["GL_VERSION"]
    ctx.release()
    return (f"{time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores, GL_RENDERER {renderer}, GL_VERSION {version}, "
            f"load average {os.getloadavg()[0]:.2f} at start")


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="256 and 512 only, fewer frames")
    p.add_argument("--study", default="all",
                   choices=("all", "peers", "overhead", "breakdown", "startup", "ablation", "scaling"))
    p.add_argument("--peers-python", default=os.environ.get("PEERS_PYTHON", DEFAULT_PEERS_PYTHON))
    p.add_argument("--out", default=os.path.join("bench-results", "peers"))
    p.add_argument("--sizes", type=int, nargs="+")
    p.add_argument("--lights", type=int, nargs="+", default=[1, 16])
    p.add_argument("--rounds", type=int)
    p.add_argument("--frames", type=int, help="frames per renderer per round")
    p.add_argument("--tiny", action="store_true", help="tiny meshes (for the test)")
    p.add_argument("--baseline", help="a checkout of this project (e.g. `git archive 94ea27f | tar -x -C DIR`): "
                                      "its renderer runs as a column 'before', in the same rounds")
    p.add_argument("--worker", choices=PEERS + ("viewer",), help=argparse.SUPPRESS)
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
    if args.worker:
        return run_worker(args.worker)
    sys.path.insert(0, ROOT)
    os.makedirs(args.out, exist_ok=True)
    header = machine_line()
    print(header, flush=True)
    results = {"machine": header, "args": {k: v for k, v in vars(args).items() if k != "worker"}}
    if args.study in ("all", "peers"):
        peers = study_peers(args, bench_meshes(args.tiny))
        results["peers"] = peers
        table = peers_table(peers)
        versions = ", ".join(f"{k} {v}" for k, v in peers["peer_versions"].items())
        with open(os.path.join(args.out, "peers.md"), "w") as fh:
            fh.write(f"{header}\npeers: {versions or 'none'}; median of {args.rounds} rounds x {args.frames} frames\n\n")
            fh.write(table)
        with open(os.path.join(args.out, "peers.csv"), "w") as fh:
            fh.write("mesh,faces,lights,size,renderer,median_ms,frames,coverage\n")
            for row in peers["rows"]:
                for name, ms in row["median_ms"].items():
                    fh.write(f"{row['mesh']},{row['faces']},{row['lights']},{row['size']},{name},{ms:.3f},"
                             f"{row['n'][name]},{row['coverage'].get(name, float('nan')):.4f}\n")
        print(table)
    studies = []
    for name, fn in (("overhead", study_overhead), ("breakdown", study_breakdown), ("startup", study_startup),
                     ("ablation", study_ablation), ("scaling", study_scaling)):
        if args.study in ("all", name):
            lines = fn(args)
            results[name] = lines
            studies += [f"## {name}", ""] + lines + [""]
            print("\n".join(lines), flush=True)
    if studies:
        with open(os.path.join(args.out, "studies.md"), "w") as fh:
            fh.write(header + "\n\n" + "\n".join(studies))
    with open(os.path.join(args.out, "results.json"), "w") as fh:
        json.dump(results, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
