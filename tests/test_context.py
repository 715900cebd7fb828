"""The headless context made on a worker thread (viewer.context.BackgroundContext), as
``python -m viewer render`` makes it: the same frames, the same errors, nothing left behind."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SCENES

from viewer import context
from viewer.errors import ContextError

DEFAULT = os.path.join(SCENES, "default.toml")

# A frame rendered the plain way (the context made on this thread, viewer.render).
PLAIN = """
import sys, numpy as np, viewer
np.save(sys.argv[2], viewer.render(viewer.load_scene(sys.argv[1])))
"""


def _python(*args):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)


@pytest.fixture(scope="module")
def mesh_scene(tmp_path_factory):
    """A scene with a 131k-face PLY, so the load takes long enough to overlap the context."""
    from viewer.bench.bigmesh import torus_arrays
    from viewer.mesh_readers import write_binary_ply

    folder = tmp_path_factory.mktemp("overlap")
    write_binary_ply(str(folder / "torus.ply"), *torus_arrays(512, 128))
    scene = folder / "torus.toml"
    scene.write_text('[render]\nsize = [160, 120]\n[camera]\neye = [0.0, 1.6, 3.2]\n'
                     '[[lights]]\ntype = "point"\nposition = [2.0, 3.0, 3.0]\n[[objects]]\nmesh = "torus.ply"\n')
    return str(scene)


@pytest.mark.parametrize("which", ["default", "mesh"])
def test_render_command_gives_the_plain_frame(tmp_path, mesh_scene, which):
    scene = DEFAULT if which == "default" else mesh_scene
    plain, cli = tmp_path / "plain.npy", tmp_path / "cli.npy"
    r = _python("-c", PLAIN, scene, str(plain))
    assert r.returncode == 0, r.stderr
    r = _python("-m", "viewer", "render", scene, "-o", str(tmp_path / "cli.png"), "--npy", str(cli))
    assert r.returncode == 0 and r.stderr == "", r.stderr
    np.testing.assert_array_equal(np.load(cli), np.load(plain))  # bit for bit


def test_a_failed_creation_is_raised_by_take(monkeypatch):
    def fail(driver=None):
        raise ContextError("cannot create a headless OpenGL context through EGL (test)")

    monkeypatch.setattr(context, "create_headless_context", fail)
    pending = context.BackgroundContext()
    with pytest.raises(ContextError, match=r"^cannot create a headless OpenGL context through EGL \(test\)$"):
        pending.take()
    pending.close()


HAND_OVER = """
import threading
from viewer import context
pending = context.BackgroundContext()
ctx = pending.take()                      # current on this (the main) thread now
egl = context._egl()
egl.eglGetCurrentContext.restype = context.ctypes.c_void_p
print("current", bool(egl.eglGetCurrentContext()) and ctx.version_code >= 330)
texture = ctx.texture((2, 2), 4)          # GL works here
print("error", ctx.error)
texture.release(); ctx.release()
unused = context.BackgroundContext()
unused.close()                            # released without being taken
live = [c for c in context._live[0] if not isinstance(c.mglo, context._invalid_object())]
print("live", len(live), "threads", threading.active_count())
"""


def test_the_context_is_handed_to_the_taking_thread_and_close_releases_an_untaken_one():
    r = _python("-c", HAND_OVER)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["current", "True", "error", "GL_NO_ERROR", "live", "0", "threads", "1"]
