"""A plain (non-editable) install must carry the shaders, the shipped assets and what the
benchmarks run by path (the peers' worker)."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import viewer

from conftest import ROOT


def test_wheel_contains_shaders_and_assets(tmp_path):
    # VIEWER_BUILD_EXTENSION=1: a failed compile is an error here, not a pure-Python wheel
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), ROOT],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "VIEWER_BUILD_EXTENSION": "1"},
    )
    assert r.returncode == 0, r.stderr[-2000:]
    wheel = next(tmp_path.glob("*.whl"))
    # the version is written once, in viewer/__init__.py; pyproject.toml reads it from there
    assert wheel.name.startswith(f"phong_viewer-{viewer.__version__}-"), wheel.name
    names = set(zipfile.ZipFile(wheel).namelist())
    for required in (
        "viewer/shaders/mesh.vert",
        "viewer/shaders/mesh.frag",
        "viewer/shaders/lighting.glsl",
        "viewer/shaders/frame.glsl",
        "viewer/assets/scenes/default.toml",
        "viewer/assets/meshes/trefoil.obj",
        "viewer/reference/pipeline.py",
        "viewer/shaders/downsample.frag",
        "viewer/bench/speed/peer_worker.py",
        "viewer/bench/speed/workload.py",
    ):
        assert required in names, required
    # the big-mesh passes, compiled from viewer/mesh/_mesh_kernels/ as the wheel is built, on Python's
    # limited API: one wheel for 3.11 and every later Python
    assert any(n.startswith("viewer/mesh/_mesh_kernels.") and n.endswith((".so", ".pyd")) for n in names), sorted(names)
    assert "viewer/mesh/_mesh_kernels.abi3.so" in names or "viewer/mesh/_mesh_kernels.pyd" in names, sorted(names)
    assert "-cp311-abi3-" in wheel.name, wheel.name
    assert "viewer/mesh/kernels_numpy.py" in names  # the passes where no compiled module loads
