"""viewer.show(x) as a user calls it: a Python process opens a real window (a private Xvfb) for
each kind of input in turn; xdotool types S (a screenshot) and Ctrl+Q; show returns None and
the next opens. Each screenshot is the frame the reference predicts for as_scene(x).
show(x, block=False): a handle at once, driving the window in its own process (update,
screenshot, close, wait), from a script and from IPython."""

from __future__ import annotations

import glob
import os
import select
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image, ImageGrab

from viewer import reference
from viewer.inputs import as_scene

from app_harness import private_display
from frames import assert_frames_agree, frame_tolerance
from material_fixtures import coloured_ply, three_group_obj

KINDS = ("scene", "scene path", "obj path", "ply path", "glb path", "trimesh", "trimesh scene", "arrays")
WAIT_S = 120.0  # a bound for slow, loaded machines; every wait ends as soon as its condition holds

CHILD = r"""
import os, sys
import numpy as np, trimesh
import viewer
sys.path.insert(0, {tests!r})

def inputs():
    mesh = trimesh.creation.icosphere(2)
    yield viewer.Scene([viewer.SceneObject("builtin:torus", material=viewer.Material(kd=(0.2, 0.6, 0.3)))])
    yield {default!r}
    yield {obj!r}
    yield {ply!r}
    yield {glb!r}
    yield mesh
    yield trimesh.Scene([mesh])
    yield (mesh.vertices, mesh.faces, None, np.abs(mesh.vertices))

for k, x in enumerate(inputs()):
    returned = viewer.show(x, size=(320, 240))
    print("closed", k, returned, flush=True)
"""


def inputs_for_reference(tmp_path, paths):
    import trimesh

    import viewer

    mesh = trimesh.creation.icosphere(2)
    return [
        viewer.Scene([viewer.SceneObject("builtin:torus", material=viewer.Material(kd=(0.2, 0.6, 0.3)))]),
        paths["default"],
        paths["obj"],
        paths["ply"],
        paths["glb"],
        mesh,
        trimesh.Scene([mesh]),
        (mesh.vertices, mesh.faces, None, np.abs(mesh.vertices)),
    ]


def test_show_opens_each_kind_of_input_and_returns_when_closed(tmp_path):
    assert shutil.which("xdotool"), "xdotool is not installed (scripts/setup.sh --test installs it)"
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    paths = {
        "default": os.path.join(root, "assets", "scenes", "default.toml"),
        "obj": three_group_obj(str(tmp_path)),
        "ply": coloured_ply(str(tmp_path)),
        "glb": os.path.join(root, "assets", "meshes", "globe.glb"),
    }
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(tests=here, **paths))
    shots = tmp_path / "shots"
    shots.mkdir()
    with private_display() as display:
        env = dict(os.environ, DISPLAY=display)
        child = subprocess.Popen(
            [sys.executable, str(script)], cwd=shots, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        try:

            def xdotool(*args):
                return subprocess.run(
                    ["xdotool", *args], env=env, check=True, timeout=WAIT_S, capture_output=True, text=True
                ).stdout.split()

            for k, kind in enumerate(KINDS):
                window = xdotool("search", "--sync", "--onlyvisible", "--name", "Phong viewer")[0]
                xdotool("mousemove", "--window", window, "60", "60")
                xdotool("key", "s")
                npy = wait_for(lambda: sorted(glob.glob(str(shots / "*.npy")))[k : k + 1], f"screenshot of {kind}")  # noqa: B023
                xdotool("key", "ctrl+q")
                line = read_line(child, f"show({kind}) to return")
                assert line == f"closed {k} None", (kind, line)
                check_screenshot(np.load(npy[0]), inputs_for_reference(tmp_path, paths)[k], kind)
            assert child.wait(WAIT_S) == 0
        finally:
            if child.poll() is None:
                child.kill()
                child.wait(10)
            err = child.stderr.read()
    assert "Traceback" not in err, err


def wait_for(found, what):
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        hit = found()
        if hit:  # screenshots are renamed into place: a listed .npy is whole
            return hit
        time.sleep(0.05)
    raise AssertionError(f"no {what} within {WAIT_S} s")


def read_line(child, what) -> str:
    ready, _, _ = select.select([child.stdout], [], [], WAIT_S)
    assert ready, f"no {what} within {WAIT_S} s"
    return child.stdout.readline().strip()


def check_screenshot(image, x, kind):
    """The window's view is the frame of as_scene(x)'s camera at the view's size."""
    scene = as_scene(x)
    height, width = image.shape[:2]
    ref, buffers = reference.render_buffers(scene, size=(width, height))
    assert image[..., 3].mean() > 0.02, kind
    assert_frames_agree(image, ref, buffers, frame_tolerance(scene))


def test_a_dropped_mesh_is_drawn_with_its_file_materials(tmp_path):
    """Dropping an OBJ + MTL on the window: its usemtl groups and maps, not the scene's material."""
    import viewer

    from app_harness import session

    mesh = three_group_obj(str(tmp_path))
    with session((320, 240)) as s:
        app = s.open(viewer.scene_from_dict({"objects": [{"mesh": "builtin:sphere"}]}), panel=False)
        app.input.on_drop([mesh])
        app.loader.wait_for_load()
        obj = app.scene.objects[0]
        assert obj.materials == "file" and [p.name for p in obj.parts] == ["checker", "red", "glossy"]
        assert "kd" in obj.parts[0].material.maps()
        s.pump()
        image = app.view_image()
        ref, buffers = reference.render_buffers(
            app.scene, size=app.area.view_size, features=app.features(), camera=app.camera
        )
        assert_frames_agree(image, ref, buffers, frame_tolerance(app.scene))
        s.close_app()


def window_ids(display) -> list[str]:
    found = subprocess.run(
        ["xdotool", "search", "--onlyvisible", "--name", "Phong viewer"],
        env=dict(os.environ, DISPLAY=display),
        capture_output=True,
        text=True,
        timeout=WAIT_S,
    )
    return found.stdout.split()


@pytest.fixture
def request_close_at_end():
    """Handles closed after the test, passed or failed, before its Xvfb goes."""
    handles = []
    yield handles.append
    for handle in handles:
        handle.close()


def test_show_without_blocking_updates_takes_screenshots_and_closes(tmp_path, request_close_at_end):
    import viewer
    from viewer.io.images import to_srgb8

    scene = viewer.Scene()
    torus = scene.add_mesh("builtin:torus", kd=[0.8, 0.3, 0.2], rotate=[60, 0, 0])
    scene.add_light("point", position=[3, 2, 3])
    scene.frame(aspect=320 / 240)
    with private_display() as display:
        started = time.monotonic()
        handle = viewer.show(scene, size=(320, 240), block=False)
        request_close_at_end(handle)
        assert isinstance(handle, viewer.ShowHandle) and time.monotonic() - started < WAIT_S
        assert len(window_ids(display)) == 1  # a real window is up while this process goes on
        first = handle.screenshot(tmp_path / "first.png")
        check_screenshot(first, scene.copy(), "show(block=False)")
        png = np.asarray(Image.open(tmp_path / "first.png").convert("RGB"))
        assert np.array_equal(png, to_srgb8(first)[..., :3])  # the window's PNG: the same 8 bits
        screen = np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB"))
        assert (screen.reshape(-1, 3)[:, None] == png.reshape(-1, 3)[::997][None]).all(-1).any(0).mean() > 0.9

        torus.material.kd = [0.2, 0.4, 0.9]  # edited in place, then shown
        handle.update(scene)
        second = handle.screenshot()
        check_screenshot(second, scene.copy(), "after update")
        covered = second[..., 3] > 0
        assert (second[covered, 2] >= first[covered, 2]).all() and second[covered, 2].mean() > 2 * first[
            covered, 2
        ].mean()

        handle.close()
        assert handle.returncode == 0 and handle.closed
        assert window_ids(display) == []
        with pytest.raises(viewer.ViewerError, match="window is closed"):
            handle.update(scene)
        handle.close()  # a second close does nothing


def test_show_without_blocking_waits_for_the_user_to_close_the_window(request_close_at_end):
    import viewer

    with private_display() as display:
        import trimesh

        handle = viewer.show(trimesh.creation.icosphere(2), size=(320, 240), block=False)  # an in-memory mesh
        request_close_at_end(handle)
        window = window_ids(display)[0]
        subprocess.run(
            ["xdotool", "key", "--window", window, "ctrl+q"],
            env=dict(os.environ, DISPLAY=display),
            check=True,
            timeout=WAIT_S,
        )
        handle.wait()
        assert handle.returncode == 0 and window_ids(display) == []


def test_show_without_blocking_names_a_bad_input_at_once(tmp_path):
    import viewer

    bad = tmp_path / "bad.toml"
    bad.write_text("[[objects]]\nmesh = 'builtin:cube'\nscale = 0\n")
    with private_display():
        with pytest.raises(viewer.SceneError, match="scale: must be non-zero"):
            viewer.show(viewer.Scene().add_mesh("builtin:cube", scale=0), block=False)
        with pytest.raises(viewer.ViewerError, match=r"bad.toml: objects\[0\].scale: must be non-zero"):
            viewer.show(bad, block=False)


IPYTHON_SESSION = """
import numpy as np, viewer
scene = viewer.Scene(); obj = scene.add_mesh("builtin:cube", rotate=[20, 30, 0], kd=0.7); scene.frame()
h = viewer.show(scene, size=(160, 120), block=False)
a = h.screenshot()
obj.material.kd = [0.9, 0.1, 0.1]; h.update(scene)
b = h.screenshot()
h.close()
print("ipython-ok", a.shape, bool(a[..., 3].mean() > 0.05), bool((b[..., 0] >= a[..., 0]).all()), h.returncode)
"""


def test_show_without_blocking_from_ipython(tmp_path):
    script = tmp_path / "session.ipy"
    script.write_text(IPYTHON_SESSION)
    with private_display() as display:
        result = subprocess.run(
            [sys.executable, "-m", "IPython", "--no-banner", "--quick", str(script)],
            env=dict(os.environ, DISPLAY=display),
            capture_output=True,
            text=True,
            timeout=WAIT_S,
        )
    assert "ipython-ok (120, 160, 4) True True 0" in result.stdout, result.stdout + result.stderr
    assert "Traceback" not in result.stderr, result.stderr
