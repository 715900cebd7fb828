"""The speed studies' workload: meshes, lights, camera and scene, the same for every renderer.

Imported by viewer/bench/speed/peers.py and viewer/bench/speed/studies.py, and loaded by path by
viewer/bench/speed/peer_worker.py (for a --baseline checkout's renderer): so it imports the
project only inside functions, and never relatively.
"""

from __future__ import annotations

import math
import os
import statistics
import time

FOV_Y = 40.0


def bench_meshes(quick_mesh: bool = False):
    """name -> viewer Mesh. The icosphere has 20,480 faces; the torus 512 x 160 x 2 = 163,840.

    viewer.mesh.meshes.torus winds its triangles clockwise seen from outside (front faces inward;
    two-sided lighting hides that); the benchmark's torus is wound the usual way round, as
    the peers expect (pyrender culls back faces)."""
    from viewer.mesh import meshes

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
        lights.append(
            {
                "position": [3.0 * math.cos(a), 2.0, 1.5 + 2.0 * math.sin(a)],
                "color": [1.0, 1.0, 1.0],
                "intensity": 12.0 / count,
            }
        )
    return lights


def our_scene(mesh, mesh_name: str, lights: list[dict], camera: dict | None = None):
    import viewer

    scene = viewer.scene_from_dict(
        {
            "render": {"specular": "blinn", "shading": "fragment"},
            "camera": dict(camera or camera_for(mesh_name), fov_y=FOV_Y, near=0.1, far=100.0),
            "ambient": {"color": 0.03},
            "lights": [
                {
                    "type": "point",
                    "position": l["position"],
                    "color": l["color"],
                    "intensity": l["intensity"],
                    "attenuation": "physical",
                }
                for l in lights
            ],
            "objects": [
                {
                    "mesh": "builtin:icosphere0",
                    "material": {"ka": 1.0, "kd": [0.8, 0.6, 0.4], "ks": 0.4, "shininess": 32.0},
                }
            ],
        }
    )
    scene.objects[0].geometry = mesh
    return scene


# --- timing ours ---------------------------------------------------------------------------


def median_ms(fn, count: int) -> float:
    """Median wall time of ``count`` calls of ``fn`` (after one untimed call), in ms."""
    fn()
    times = []
    for _ in range(count):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def machine_line() -> str:
    from viewer.context import create_headless_context

    ctx = create_headless_context()
    renderer, version = ctx.info["GL_RENDERER"], ctx.info["GL_VERSION"]
    ctx.release()
    return (
        f"{time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores, GL_RENDERER {renderer}, GL_VERSION {version}, "
        f"load average {os.getloadavg()[0]:.2f} at start"
    )
