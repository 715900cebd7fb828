"""The peers' side of the peers study: one renderer served over JSON lines on stdin/stdout.

    PEERS_PYTHON viewer/bench/speed/peer_worker.py --worker pyrender|polyscope|viewer

Run by path (never imported) under the peers' own interpreter, which has neither the project
nor its dependencies: so this file imports only the standard library and, inside each worker,
numpy and the peer. The "viewer" worker is our renderer from whatever checkout is on
PYTHONPATH (the speed studies' --baseline), with the scene built by workload.py beside this
file. The client side is viewer/bench/speed/peers.py (PeerProcess).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PEERS = ("pyrender", "polyscope")


def _worker_pyrender():
    import numpy as np
    import pyrender
    import pyrender.renderer

    # pyrender shades at most MAX_N_LIGHTS (4) point lights, the closest ones; same work = all 16.
    pyrender.renderer.MAX_N_LIGHTS = 16
    state = {}

    def setup(msg):
        data = np.load(msg["mesh"])
        material = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=[0.8, 0.6, 0.4, 1.0], metallicFactor=0.0, roughnessFactor=0.5
        )
        primitive = pyrender.Primitive(
            positions=data["positions"].astype(np.float32),
            normals=data["normals"].astype(np.float32),
            indices=data["indices"].astype(np.uint32),
            material=material,
        )
        scene = pyrender.Scene(ambient_light=[0.03, 0.03, 0.03], bg_color=[0.0, 0.0, 0.0, 0.0])
        scene.add(pyrender.Mesh([primitive]))
        cam = msg["camera"]
        scene.add(
            pyrender.PerspectiveCamera(yfov=math.radians(msg["fov_y"]), aspectRatio=1.0, znear=0.1, zfar=100.0),
            pose=np.linalg.inv(_look_at(cam["eye"], cam["target"], cam["up"])),
        )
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
        ps.register_surface_mesh("mesh", data["positions"], data["indices"], smooth_shade=True, color=(0.8, 0.6, 0.4))
        size = msg["size"]
        ps.set_window_size(size, size)
        ps.set_length_scale(2.0)
        ps.set_bounding_box((-1.5, -1.5, -1.5), (1.5, 1.5, 1.5))
        cam = msg["camera"]
        look = np.subtract(cam["target"], cam["eye"])
        ps.set_view_camera_parameters(
            ps.CameraParameters(
                ps.CameraIntrinsics(fov_vertical_deg=msg["fov_y"], aspect=1.0),
                ps.CameraExtrinsics(root=cam["eye"], look_dir=look, up_dir=cam["up"]),
            )
        )

    def frame():
        image = ps.screenshot_to_buffer(transparent_bg=True)  # (H, W, 4) uint8, alpha = coverage
        state["last"] = image
        return image

    def coverage():
        return float((state["last"][..., 3] > 0).mean())

    import importlib.metadata

    return importlib.metadata.version("polyscope"), setup, frame, coverage


def _workload():
    """workload.py beside this file, loaded by path (the package may be another checkout's)."""
    spec = importlib.util.spec_from_file_location("bench_workload", os.path.join(HERE, "workload.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _worker_viewer():
    """Our renderer from whatever checkout is on PYTHONPATH (--baseline: the code before)."""
    import numpy as np

    import viewer
    from viewer.features import derive_features
    from viewer.mesh.meshes import Mesh
    from viewer.renderer import HeadlessRenderer

    workload = _workload()
    renderer = HeadlessRenderer()
    state = {}

    def setup(msg):
        data = np.load(msg["mesh"])
        mesh = Mesh(data["positions"], data["normals"], data["indices"], "bench")
        scene = workload.our_scene(mesh, "bench", msg["lights"], msg["camera"])
        size = msg["size"]
        state.update(
            scene=scene, features=derive_features(scene), size=(size, size), out=np.empty((size, size, 4), np.float32)
        )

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
        version, setup, frame, coverage = {
            "pyrender": _worker_pyrender,
            "polyscope": _worker_polyscope,
            "viewer": _worker_viewer,
        }[name]()
    except Exception as exc:
        for _hello in sys.stdin:  # answer the hello with the reason, then stop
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--worker", required=True, choices=PEERS + ("viewer",))
    return run_worker(parser.parse_args(argv).worker)


if __name__ == "__main__":
    sys.exit(main())
