"""The peers study: our renderer against pyrender and polyscope, frame plus readback.

The peers run in worker subprocesses under their own interpreter (viewer/bench/speed/peer_worker.py,
run by path); our renderer runs here. :func:`run_rounds` times every renderer in rounds,
taking turns, so load from other processes falls on all of them alike. Options and the
set-up of the peers' virtual environment: viewer/bench/speed/studies.py.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from .workload import FOV_Y, camera_for, light_ring, our_scene

WORKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "peer_worker.py")
DEFAULT_PEERS_PYTHON = "/tmp/peers-venv/bin/python"
PEERS = ("pyrender", "polyscope")


class OurRenderer:
    """Our HeadlessRenderer with a preallocated readback array per size."""

    def __init__(
        self, samples: int = 1, name: str | None = None, cull: bool = True, reorder: bool = True, deferred="auto"
    ):
        from dataclasses import replace

        from viewer.renderer import HeadlessRenderer

        self.samples = samples
        self.name = name or ("ours" if samples == 1 else f"ours {samples}x")
        self.renderer = HeadlessRenderer()
        renderer = self.renderer.renderer
        renderer.use_policy(
            replace(renderer.policy, cull_closed_back_faces=cull, reorder_meshes=reorder, deferred=deferred)
        )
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
    """A worker (peer_worker.py --worker NAME) under the peers' Python, spoken to in JSON lines."""

    def __init__(
        self, name: str, python: str, mesh_files: dict[str, str], kind: str | None = None, pythonpath: str | None = None
    ):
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
        self.proc = subprocess.Popen(
            [python, WORKER, "--worker", kind],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            cwd=self.scratch,
        )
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
        self._call(
            {
                "cmd": "setup",
                "mesh": self.mesh_files[mesh_name],
                "camera": camera_for(mesh_name),
                "fov_y": FOV_Y,
                "size": size,
                "lights": lights,
            }
        )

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


def start_peers(python: str | None, mesh_files: dict[str, str]):
    """(running peers, {name: why not}) for the peers that could be started."""
    running, missing = [], {}
    for name in PEERS:
        if python is None:
            missing[name] = "not run (--peers-python none)"
            continue
        if not os.path.exists(python):
            missing[name] = (
                f"not installed: {python} does not exist (see the set-up lines in viewer/bench/speed/studies.py)"
            )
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
                    order = active[k % len(active) :] + active[: k % len(active)]
                    for r in order:
                        times[r.name] += r.frames(args.frames)
                for r in active:
                    coverage[r.name] = r.coverage()
                row = {
                    "mesh": mesh_name,
                    "faces": mesh.face_count,
                    "lights": n_lights,
                    "size": size,
                    "median_ms": {n: statistics.median(t) for n, t in times.items() if t},
                    "n": {n: len(t) for n, t in times.items()},
                    "coverage": coverage,
                    "failed": failed,
                }
                rows.append(row)
                print(_row_line(row), flush=True)
    return rows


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
