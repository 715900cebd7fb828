"""``python -m viewer bench --study bigmesh``: time to first frame, peak memory and frame time
against face count, ours and polyscope, each in processes of its own.

Meshes: closed tori of R x S x 2 triangles (1 M, 4 M, 16 M faces) written as binary PLY
(float32 vertices, uchar-counted int32 triangles) into a scratch folder. Per mesh and
renderer, two fresh processes:

- first frame: the whole process from its start to its exit, scene file to a PNG on disk.
  Ours is ``python -m viewer render scene.toml -o out.png`` (a one-shot render: big meshes
  are not analysed); polyscope is this file run as ``--worker polyscope-first`` under the
  peers' Python: the PLY read with one NumPy structured read (the fastest a polyscope
  script gets), ``register_surface_mesh``, ``screenshot``. Peak memory is the process's
  VmHWM as it exits (ru_maxrss would carry the forking parent's peak).
- frames: load, one untimed frame (uploads, and for ours the analyses of an interactive
  session), then the median of timed frames (render + readback to an array): still frames
  of one camera, then moving ones, the eye turned ORBIT_STEP_DEG about the axis each frame
  (ours then filters the mesh's triangles anew every frame: viewer/renderer/coverage.py).

polyscope lives in a virtual environment of its own (never a project dependency)::

    python -m venv /tmp/peers-venv && /tmp/peers-venv/bin/pip install polyscope numpy

``BIGMESH_PEERS_PYTHON`` overrides that interpreter. Size 512 x 512, one point light
(polyscope: its default matcap, no lights). Writes bigmesh.md (table) and bigmesh.png.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

PEERS_PYTHON = os.environ.get("BIGMESH_PEERS_PYTHON", "/tmp/peers-venv/bin/python")
# (rings, sides): faces = 2 * rings * sides
TORI = {"1M": (1024, 512), "4M": (2048, 1024), "16M": (4096, 2048)}
QUICK_TORI = {"250k": (512, 256), "1M": (1024, 512)}
ROUNDS = {"250k": 5, "1M": 5, "4M": 5, "16M": 5}  # fresh processes per round; medians reported
ORBIT_SIZE = (880, 800)  # the viewer's window: frames of the stand-in drawn while orbiting
SIZE = 512
FRAMES = 5
ORBIT_STEP_DEG = 1.0
EYE, FOV_Y = (0.0, 1.6, 3.2), 40.0
PLY_VERTEX = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
PLY_FACE = [("n", "u1"), ("v", "<i4", 3)]

SCENE = """[render]
size = [{size}, {size}]
background = [0.0, 0.0, 0.0]
[camera]
eye = [{eye[0]}, {eye[1]}, {eye[2]}]
target = [0.0, 0.0, 0.0]
fov_y = {fov}
[[lights]]
type = "point"
position = [2.0, 3.0, 3.0]
[[objects]]
mesh = "{mesh}"
[objects.material]
kd = [0.8, 0.6, 0.4]
"""


def torus_arrays(rings: int, sides: int, major: float = 1.0, minor: float = 0.35):
    """A closed torus, float32 vertices and int32 triangles, CCW from outside, made row by row."""
    import numpy as np

    u = np.linspace(0, 2 * np.pi, rings, endpoint=False, dtype=np.float32)
    w = np.linspace(0, 2 * np.pi, sides, endpoint=False, dtype=np.float32)
    r = major + minor * np.cos(w)
    positions = np.empty((rings, sides, 3), np.float32)
    positions[..., 0] = np.cos(u)[:, None] * r[None, :]
    positions[..., 1] = (minor * np.sin(w))[None, :]
    positions[..., 2] = -np.sin(u)[:, None] * r[None, :]
    i = np.arange(rings, dtype=np.int32)[:, None]
    j = np.arange(sides, dtype=np.int32)[None, :]
    a = i * sides + j
    b = ((i + 1) % rings) * sides + j
    c = ((i + 1) % rings) * sides + (j + 1) % sides
    d = i * sides + (j + 1) % sides
    faces = np.empty((rings, sides, 2, 3), np.int32)
    faces[:, :, 0] = np.stack(np.broadcast_arrays(a, c, d), -1)
    faces[:, :, 1] = np.stack(np.broadcast_arrays(a, b, c), -1)
    return positions.reshape(-1, 3), faces.reshape(-1, 3)


def _hwm_mib() -> float:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmHWM:")) / 1024.0


# --- workers (run in fresh processes; the polyscope ones under the peers' Python) ------------


def _read_ply(path: str):
    """The study's own PLY layout in two structured reads (a polyscope user's fastest way)."""
    import numpy as np

    with open(path, "rb") as f:
        header = []
        while not header or header[-1] != "end_header":
            header.append(f.readline().decode("ascii").strip())
        offset = f.tell()
    counts = {line.split()[1]: int(line.split()[2]) for line in header if line.startswith("element")}
    vertices = np.fromfile(path, np.dtype(PLY_VERTEX), counts["vertex"], offset=offset)
    faces = np.fromfile(path, np.dtype(PLY_FACE), counts["face"], offset=offset + vertices.nbytes)["v"]
    return vertices.view("<f4").reshape(-1, 3), np.ascontiguousarray(faces)


def _orbit_eye(step: int) -> tuple[float, float, float]:
    """EYE turned step * ORBIT_STEP_DEG about the y axis."""
    import math

    a = math.radians(step * ORBIT_STEP_DEG)
    return (EYE[0] * math.cos(a) + EYE[2] * math.sin(a), EYE[1], -EYE[0] * math.sin(a) + EYE[2] * math.cos(a))


def _polyscope_camera(ps, eye):
    import numpy as np

    ps.set_view_camera_parameters(
        ps.CameraParameters(
            ps.CameraIntrinsics(fov_vertical_deg=FOV_Y, aspect=1.0),
            ps.CameraExtrinsics(root=eye, look_dir=np.negative(eye), up_dir=(0.0, 1.0, 0.0)),
        )
    )


def _polyscope(mesh_path: str):
    import polyscope as ps

    ps.set_allow_headless_backends(True)
    ps.init("openGL3_egl")
    ps.set_ground_plane_mode("none")
    ps.set_window_size(SIZE, SIZE)
    positions, faces = _read_ply(mesh_path)
    ps.register_surface_mesh("mesh", positions, faces, smooth_shade=True, color=(0.8, 0.6, 0.4))
    _polyscope_camera(ps, EYE)
    return ps


def worker(kind: str, path: str, out: str) -> int:
    """One measurement in this process; prints a JSON line."""
    result = {}
    if kind == "polyscope-first":
        ps = _polyscope(path)
        ps.screenshot(out, transparent_bg=False)
    elif kind == "polyscope-frames":
        ps = _polyscope(path)
        ps.screenshot_to_buffer()
        times = []
        for _ in range(FRAMES):
            start = time.perf_counter()
            ps.screenshot_to_buffer()
            times.append(time.perf_counter() - start)
        result["frame_s"] = sorted(times)[len(times) // 2]
        times = []
        for step in range(1, FRAMES + 1):
            start = time.perf_counter()
            _polyscope_camera(ps, _orbit_eye(step))
            ps.screenshot_to_buffer()
            times.append(time.perf_counter() - start)
        result["moving_frame_s"] = sorted(times)[len(times) // 2]
    elif kind == "ours-frames":
        import numpy as np

        from viewer.io.scene_load import load_scene
        from viewer.renderer import HeadlessRenderer
        from viewer.scene import Camera

        scene = load_scene(path)
        with HeadlessRenderer() as renderer:  # an interactive session: analyses on
            image = np.empty((SIZE, SIZE, 4), np.float32)
            start = time.perf_counter()
            renderer.render(scene, out=image)
            result["first_frame_s"] = time.perf_counter() - start
            times = []
            for _ in range(FRAMES):
                start = time.perf_counter()
                renderer.render(scene, out=image)
                times.append(time.perf_counter() - start)
            result["frame_s"] = sorted(times)[len(times) // 2]
            result["coverage"] = float((image[..., 3] > 0).mean())
            times = []
            for step in range(1, FRAMES + 1):
                camera = Camera(eye=_orbit_eye(step), target=scene.camera.target, fov_y=FOV_Y)
                start = time.perf_counter()
                renderer.render(scene, camera=camera, out=image)
                times.append(time.perf_counter() - start)
            result["moving_frame_s"] = sorted(times)[len(times) // 2]
            from viewer.mesh import standins as lod

            mesh = scene.objects[0].geometry
            policy = renderer.renderer.policy
            if policy.needs_stand_in(mesh.face_count):  # what the viewer draws while orbiting, at its window size
                start = time.perf_counter()
                stand_in = lod.simplify(mesh, policy.stand_in_faces)
                result["simplify_s"] = time.perf_counter() - start
                result["stand_in_faces"] = stand_in.face_count
                scene.objects[0].geometry = stand_in
                orbit = np.empty((ORBIT_SIZE[1], ORBIT_SIZE[0], 4), np.float32)
                renderer.render(scene, size=ORBIT_SIZE, out=orbit)
                times = []
                for _ in range(FRAMES):
                    start = time.perf_counter()
                    renderer.render(scene, size=ORBIT_SIZE, out=orbit)
                    times.append(time.perf_counter() - start)
                result["orbit_frame_s"] = sorted(times)[len(times) // 2]
    elif kind == "ours-first":
        import runpy

        # `python -m viewer render` as a user runs it; it may end with os._exit once its files
        # are written, so the peak is reported on the way out.
        real_exit = os._exit

        def report_and_exit(status):
            print("BIGMESH " + json.dumps({"peak_mib": _hwm_mib()}), flush=True)
            real_exit(status)

        os._exit = report_and_exit
        sys.argv = ["viewer", "render", path, "-o", out]
        try:
            runpy.run_module("viewer", run_name="__main__")
        except SystemExit as exc:
            if exc.code:
                raise
    result["peak_mib"] = _hwm_mib()
    print("BIGMESH " + json.dumps(result), flush=True)
    return 0


# --- the study --------------------------------------------------------------------------------


def _warm(path: str) -> None:
    """Read ``path`` once, so the next process finds it in the page cache: a big process before
    it may have pushed the file out, and whoever ran first in a round would pay the disk."""
    with open(path, "rb") as f:
        while f.read(16 << 20):
            pass


def _run(args: list[str], env=None, cwd=None) -> dict:
    start = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, env=env, cwd=cwd)
    wall = time.perf_counter() - start
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("BIGMESH ")), None)
    if proc.returncode != 0 or line is None:
        tail = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
        return {"error": f"exit {proc.returncode}: {tail}"}
    return dict(json.loads(line[len("BIGMESH ") :]), wall_s=wall)


def _median_of(rounds: list[dict]) -> dict:
    """Per key, the median over the rounds that have it (errors: the first one)."""
    ok = [r for r in rounds if "error" not in r]
    if not ok:
        return rounds[0]
    keys = {k for r in ok for k, v in r.items() if isinstance(v, (int, float))}
    out = {k: sorted(r[k] for r in ok if k in r)[len([r for r in ok if k in r]) // 2] for k in keys}
    out["rounds"] = len(ok)
    return out


def measure(label: str, rings: int, sides: int, scratch: str, peers_python: str | None, rounds: int = 1) -> dict:
    """One row: the mesh written, then per round ours and polyscope in turn, first frame
    then frames, each in a fresh process; the medians over the rounds."""
    from viewer.io.ply import write_binary_ply

    mesh_path = os.path.join(scratch, f"torus_{label}.ply")
    positions, faces = torus_arrays(rings, sides)
    write_binary_ply(mesh_path, positions, faces)
    os.sync()  # the file's pages written back before any timing (no write-back during a measurement)
    row = {
        "label": label,
        "faces": int(faces.shape[0]),
        "vertices": int(positions.shape[0]),
        "file_mb": os.path.getsize(mesh_path) / 1e6,
    }
    del positions, faces
    scene_path = os.path.join(scratch, f"torus_{label}.toml")
    with open(scene_path, "w") as f:
        f.write(SCENE.format(size=SIZE, eye=EYE, fov=FOV_Y, mesh=os.path.basename(mesh_path)))
    png = os.path.join(scratch, "out.png")
    here = os.path.abspath(__file__)
    root = os.path.dirname(os.path.dirname(os.path.dirname(here)))
    ours_env = dict(os.environ, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    peer_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    cwd = tempfile.mkdtemp(prefix="bigmesh-polyscope-")  # polyscope writes imgui.ini here
    runs: dict[str, list[dict]] = {}
    for _ in range(rounds):
        for kind in ("first", "frames"):
            _warm(mesh_path)
            runs.setdefault(f"ours_{kind}", []).append(
                _run([sys.executable, here, "--worker", f"ours-{kind}", scene_path, png], ours_env)
            )
            if peers_python:
                _warm(mesh_path)
                runs.setdefault(f"polyscope_{kind}", []).append(
                    _run([peers_python, here, "--worker", f"polyscope-{kind}", mesh_path, png], peer_env, cwd)
                )
    row.update({key: _median_of(values) for key, values in runs.items()})
    os.remove(mesh_path)
    shutil.rmtree(cwd, ignore_errors=True)
    return row


def _cell(entry: dict, key: str, fmt: str) -> str:
    value = entry.get(key)
    return format(value, fmt) if value is not None else "—"


def _ratio(a: dict, b: dict, key: str) -> str:
    if a.get(key) and b.get(key):
        return f"{a[key] / b[key]:.2f}"
    return "—"


def table(rows: list[dict]) -> str:
    """The Markdown table: per face count, ours and polyscope, and the ratios polyscope / ours
    (ours / polyscope for memory)."""
    lines = [
        "| faces | file MB | first frame s: ours | polyscope | polyscope / ours | peak RSS MiB: ours"
        " | polyscope | ours / polyscope | frame ms: ours | polyscope | polyscope / ours"
        " | camera moving, frame ms: ours | polyscope | polyscope / ours"
        " | orbit at 880x800: stand-in faces | ms | simplify s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        of, pf = r["ours_first"], r.get("polyscope_first", {})
        om, pm = r["ours_frames"], r.get("polyscope_frames", {})
        frame = {k: ({"ms": v["frame_s"] * 1e3} if "frame_s" in v else {}) for k, v in (("o", om), ("p", pm))}
        moving = {
            k: ({"ms": v["moving_frame_s"] * 1e3} if "moving_frame_s" in v else {}) for k, v in (("o", om), ("p", pm))
        }
        lines.append(
            f"| {r['faces']:,} | {r['file_mb']:.0f} | {_cell(of, 'wall_s', '.2f')} | "
            f"{_cell(pf, 'wall_s', '.2f')} | {_ratio(pf, of, 'wall_s')} | {_cell(of, 'peak_mib', '.0f')} | "
            f"{_cell(pf, 'peak_mib', '.0f')} | {_ratio(of, pf, 'peak_mib')} | "
            f"{_cell(frame['o'], 'ms', '.0f')} | {_cell(frame['p'], 'ms', '.0f')} | "
            f"{_ratio(frame['p'], frame['o'], 'ms')} | {_cell(moving['o'], 'ms', '.0f')} | "
            f"{_cell(moving['p'], 'ms', '.0f')} | {_ratio(moving['p'], moving['o'], 'ms')} | "
            f"{_cell(om, 'stand_in_faces', ',')} | "
            f"{_cell({'ms': om['orbit_frame_s'] * 1e3} if 'orbit_frame_s' in om else {}, 'ms', '.0f')} | "
            f"{_cell(om, 'simplify_s', '.1f')} |"
        )
    errors = [
        f"- {r['label']} {k}: {v['error']}" for r in rows for k, v in r.items() if isinstance(v, dict) and "error" in v
    ]
    return "\n".join(lines + ([""] + errors if errors else [])) + "\n"


def plot(rows: list[dict], out_dir: str) -> str:
    from ..plots import pyplot, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    faces = [r["faces"] for r in rows]
    for ax, (title, key, scale, kinds) in zip(
        axes,
        (
            ("time to first frame (s)", "wall_s", 1.0, "first"),
            ("peak RSS (MiB)", "peak_mib", 1.0, "first"),
            ("frame time (ms)", "frame_s", 1e3, "frames"),
        ),
    ):
        still = ", still camera" if key == "frame_s" else ""
        curves = [(who, style, key, who + still) for who, style in (("ours", "o-"), ("polyscope", "s--"))]
        if key == "frame_s":
            curves += [
                (who, style, "moving_frame_s", f"{who}, camera moving")
                for who, style in (("ours", "o:"), ("polyscope", "s:"))
            ]
        for who, style, field, label in curves:
            values = [r.get(f"{who}_{kinds}", {}).get(field) for r in rows]
            ax.plot(faces, [v * scale if v is not None else float("nan") for v in values], style, label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("faces")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend()
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "bigmesh.png"))
    plt.close(fig)
    return "bigmesh.png"


def run(quick: bool, out_dir: str) -> int:
    """The study; quick: 250k and 1M faces."""
    peers_python = PEERS_PYTHON if os.path.exists(PEERS_PYTHON) else None
    if peers_python is None:
        print(f"polyscope not run: {PEERS_PYTHON} missing (see viewer/bench/speed/bigmesh.py)", file=sys.stderr)
    scratch = tempfile.mkdtemp(prefix="bigmesh-")
    rows = []
    for label, (rings, sides) in (QUICK_TORI if quick else TORI).items():
        rows.append(measure(label, rings, sides, scratch, peers_python, ROUNDS[label]))
        print(json.dumps(rows[-1]), flush=True)
    shutil.rmtree(scratch, ignore_errors=True)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    text = f"{time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} cores, load average {load} at the end\n\n" + table(
        rows
    )
    from ..results import write_text

    for name, body in (("bigmesh.md", text), ("bigmesh.json", json.dumps(rows, indent=1))):
        write_text(os.path.join(out_dir, name), body)
    print(text)
    print(f"wrote {os.path.join(out_dir, 'bigmesh.md')} and {os.path.join(out_dir, plot(rows, out_dir))}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "--worker":
        sys.exit(worker(sys.argv[2], sys.argv[3], sys.argv[4]))
    sys.exit(f"usage: {sys.argv[0]} --worker KIND PATH OUT (the study runs as python -m viewer bench --study bigmesh)")
