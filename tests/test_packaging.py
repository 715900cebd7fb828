"""A plain (non-editable) install must carry the shaders, the shipped assets and what the
benchmarks run by path (the peers' worker)."""

from __future__ import annotations

import subprocess
import sys
import zipfile

from conftest import ROOT


def test_wheel_contains_shaders_and_assets(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                        "-w", str(tmp_path), ROOT], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    wheel = next(tmp_path.glob("*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for required in ("viewer/shaders/mesh.vert", "viewer/shaders/mesh.frag", "viewer/shaders/lighting.glsl",
                     "viewer/shaders/frame.glsl", "viewer/assets/scenes/default.toml",
                     "viewer/assets/meshes/trefoil.obj", "viewer/reference/pipeline.py",
                     "viewer/shaders/downsample.frag", "viewer/bench/speed/peer_worker.py", "viewer/bench/speed/workload.py"):
        assert required in names, required
    # the big-mesh passes, compiled from viewer/mesh/_mesh_kernels/ as the wheel is built
    assert any(n.startswith("viewer/mesh/_mesh_kernels.") and n.endswith((".so", ".pyd")) for n in names), sorted(names)
