"""An install on a machine without a C compiler: `CC=/nonexistent pip install .` into a clean
virtual environment (conftest's clean_install, shared with the docs' CI job) gives a working
viewer on the NumPy mesh passes (viewer/mesh/kernels_numpy.py), and a 600k-face PLY renders
with the same pixels as the compiled build's."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from torus_scenes import torus_scene_text, write_torus_ply

SIZE = (320, 240)
# 600 x 500 x 2 = 600,000 faces, over the notice's threshold and the covering pass's
RINGS, SIDES = 600, 500


def _render(python, scene, out, env):
    """(the frame's float values, stderr) of `python -m viewer render`, run beside the scene (from
    the source tree, -m would import the source tree's viewer)."""
    r = subprocess.run(
        [python, "-m", "viewer", "render", scene, "-o", out + ".png", "--npy", out + ".npy"],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=os.path.dirname(scene),
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return np.load(out + ".npy"), r.stderr


def test_an_install_without_a_compiler_renders_a_big_ply_like_the_compiled_build(tmp_path, clean_install):
    try:
        from viewer.mesh import _mesh_kernels  # noqa: F401
    except ImportError:
        pytest.fail("this suite's own install must have the compiled passes to compare with")
    python, env = clean_install.python, clean_install.env
    probe = subprocess.run(
        [
            python,
            "-c",
            "import viewer, viewer.mesh.analysis as a, viewer.mesh.kernels as k; "
            "print(k.name(a._kernels), viewer.__file__)",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
        cwd=str(tmp_path),
    )
    backend, where = probe.stdout.split()
    assert backend == "numpy" and os.path.dirname(clean_install.bin) in where, probe.stdout + probe.stderr

    _, faces = write_torus_ply(tmp_path / "big.ply", RINGS, SIDES)
    (tmp_path / "big.toml").write_text(torus_scene_text("big.ply", SIZE))
    scene = str(tmp_path / "big.toml")
    plain, notice = _render(python, scene, str(tmp_path / "plain"), env)
    compiled, quiet = _render(sys.executable, scene, str(tmp_path / "compiled"), env)
    assert f"{len(faces)} faces on the NumPy mesh passes (viewer.mesh._mesh_kernels is not built)" in notice
    assert "NumPy mesh passes" not in quiet
    assert plain.shape == (SIZE[1], SIZE[0], 4) and np.isfinite(plain).all()
    assert (plain != plain[0, 0]).any()  # the torus is in the frame
    np.testing.assert_array_equal(plain, compiled)
