"""The desktop viewer in a real window (a private Xvfb; llvmpipe through GLX), driven
through its input handlers, its imgui panel and, once, real X events from xdotool.

What the window draws is checked against the NumPy reference (tests/frames.py
tolerances) and against HeadlessRenderer output for the same state (exactly: same
driver, same shaders, same float32 target).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.app.controls import ViewOptions
from viewer.app.input import keymap as K
from viewer.app.ui.status import build_status
from viewer.renderer import HeadlessRenderer
from viewer.tonemap import display_pixels

from app_harness import live_gl_objects, session
from conftest import SCENES
from frames import assert_frames_agree, frame_tolerance

DEFAULT = os.path.join(SCENES, "default.toml")
SMALL = (96, 72)  # the reference renders each checked frame: keep them small


@pytest.fixture(scope="module")
def viewer_session():
    with session((320, 240)) as s:
        yield s


@pytest.fixture(autouse=True)
def _window_checks(viewer_session):
    """Every test leaves no GL error behind (as conftest checks for the EGL context), and
    the next one starts with a 320x240 window."""
    yield
    app = viewer_session.app
    if app is not None:
        assert app.ctx.error == "GL_NO_ERROR"
        if viewer_session.window.window_size() != (320, 240):
            resize(viewer_session, (320, 240))


@pytest.fixture(scope="module")
def window_headless(viewer_session):
    """HeadlessRenderer on the window's context: the same state must give the same pixels.
    (Not conftest's EGL ``headless``: an EGL context made current here would take the
    window's GL calls.)"""
    renderer = HeadlessRenderer(ctx=viewer_session.window.ctx)
    yield renderer
    renderer.release()


def make_scene():
    """A sphere under a point light (attenuated) and a directional light, with ambient."""
    return viewer.scene_from_dict(
        {
            "render": {"background": [0.02, 0.03, 0.04]},
            "camera": {"eye": [0.3, 0.4, 3.2]},
            "ambient": {"color": 0.08},
            "lights": [
                {
                    "type": "point",
                    "position": [2.0, 2.0, 3.0],
                    "attenuation": "plausible",
                    "coefficients": [1.0, 0.05, 0.01],
                },
                {"type": "directional", "direction": [1.0, -0.5, -0.6], "color": [0.3, 0.4, 0.7]},
            ],
            "objects": [
                {
                    "mesh": "builtin:sphere",
                    "material": {"ka": [0.9, 0.4, 0.2], "kd": [0.8, 0.4, 0.2], "ks": 0.5, "shininess": 40.0},
                }
            ],
        }
    )


def resize(s, size) -> None:
    """A real window resize; waits (bounded) for the framebuffer callback."""
    s.window.glfw.set_window_size(s.window.handle, *size)
    for _ in range(200):
        s.pump()
        if s.app.area.framebuffer_size == tuple(size):
            return
        time.sleep(0.005)
    raise AssertionError(f"window did not resize to {size}: {s.app.area.framebuffer_size}")


def check_against_reference(app, min_interior=100):
    gpu = app.view_image()
    ref, buffers = reference.render_buffers(
        app.scene, size=app.area.view_size, features=app.features(), camera=app.camera
    )
    assert_frames_agree(gpu, ref, buffers, frame_tolerance(app.scene), min_interior=min_interior)
    return gpu


def test_first_frame_is_the_headless_render_and_agrees_with_the_reference(viewer_session, window_headless):
    app = viewer_session.open(viewer.load_scene(DEFAULT), scene_path=DEFAULT)
    assert app.area.view_size == (320, 240) and app.ctx.error == "GL_NO_ERROR"
    image = app.view_image()
    assert app.camera == app.scene.camera  # untouched: exactly the scene's camera
    np.testing.assert_array_equal(image, window_headless.render(app.scene, size=(320, 240)))
    check_against_reference(app)


def test_the_window_shows_the_srgb_of_the_view(viewer_session):
    app = viewer_session.open(viewer.load_scene(DEFAULT))
    app.input.on_key(K.KEY_TAB)  # hide the panel: the whole window is the 3D view
    app.input.on_key(ord("M"))  # and the light markers
    viewer_session.pump(2)
    shown = viewer_session.screen().astype(int)
    expected = display_pixels(app.view_image()[..., :3]).astype(int)
    # GLSL pow and NumPy's power may round the last bit apart: at most 1 of 255.
    assert np.abs(shown - expected).max() <= 1
    assert (shown != expected).mean() < 0.01


CONTROL_CHANGES = [
    ("render.specular", "phong"),
    ("render.shading", "vertex"),
    ("render.shading", "fragment"),
    ("ambient", (0.3, 0.1, 0.05)),
    ("eye_attenuation.model", "plausible"),
    ("eye_attenuation.coefficients", (1.0, 0.1, 0.05)),
    ("eye_attenuation.model", "physical"),
    ("objects[0].material.ka", (0.1, 0.9, 0.1)),
    ("objects[0].material.kd", (0.2, 0.3, 0.9)),
    ("objects[0].material.ks", (1.0, 0.2, 0.2)),
    ("objects[0].material.shininess", 400.0),
    ("objects[0].material.ks", (0.0, 0.0, 0.0)),  # no specular code at all now
    ("objects[0].material.ks", (0.6, 0.6, 0.6)),
    ("lights[0].color", (1.0, 0.5, 0.2)),
    ("lights[0].intensity", 2.5),
    ("lights[0].position", (-2.0, 1.0, 3.0)),
    ("lights[0].attenuation", "physical"),
    ("lights[0].attenuation", "plausible"),
    ("lights[0].coefficients", (1.0, 0.5, 0.2)),
    ("lights[0].attenuation", "none"),
    ("lights[1].direction", (-0.5, -1.0, -0.2)),
    ("lights[1].type", "point"),
    ("lights[1].position", (0.0, -3.0, 2.0)),
    ("lights[0].enabled", False),
]


def test_every_control_changes_the_frame_as_the_reference_predicts(viewer_session):
    app = viewer_session.open(make_scene())
    resize(viewer_session, SMALL)
    try:
        before = check_against_reference(app)
        for key, value in CONTROL_CHANGES:
            assert app.controls.set(key, value), app.messages
            viewer_session.pump()
            after = check_against_reference(app)
            assert not np.array_equal(before, after), f"{key} = {value} left the frame unchanged"
            before = after
        # the uber shader draws the same equations through uniforms
        assert app.controls.set("view.uber", True)
        viewer_session.pump()
        check_against_reference(app)
        assert all(f.uber for f in app.view.drawn_features)
        app.controls.set("view.uber", False)
        # add and remove lights
        for action in (
            lambda: app.add_light("point"),
            lambda: app.add_light("directional"),
            lambda: app.remove_light(1),
        ):  # light 0 is off: removing it changes nothing
            action()
            viewer_session.pump()
            after = check_against_reference(app)
            assert not np.array_equal(before, after)
            before = after
    finally:
        resize(viewer_session, (320, 240))


def test_controls_refuse_what_the_scene_loader_would_refuse(viewer_session):
    app = viewer_session.open(make_scene(), panel=False)
    scene = app.scene
    for key, bad in (
        ("objects[0].material.kd", (-0.1, 0.2, 0.3)),
        ("lights[1].direction", (0.0, 0.0, 0.0)),
        ("ambient", (float("nan"), 0.0, 0.0)),
        ("lights[0].coefficients", (0.0, 0.0, 0.0)),
        ("render.specular", "cook-torrance"),
    ):
        before = app.controls.get(key).get()
        assert not app.controls.set(key, bad)
        assert app.controls.get(key).get() == before
        assert app.messages[-1].level == "error"
    assert app.controls.set("objects[0].material.shininess", 1e9)
    assert scene.objects[0].material.shininess == 1e7  # clamped to the loader's maximum


def test_panel_widgets_drive_the_scene(viewer_session, window_headless):
    """Real imgui clicks and drags on the panel, where a user would put the mouse."""
    app = viewer_session.open(make_scene())
    resize(viewer_session, (800, 760))  # room for the panel beside the view
    try:
        check_panel_widgets(viewer_session, app, window_headless)
    finally:
        resize(viewer_session, (320, 240))


def check_panel_widgets(viewer_session, app, window_headless):
    # the view sits right of the panel and above the status bar, in framebuffer pixels
    px0, py0, px1, py1 = app.panel.rects["panel"]
    sx0, sy0, sx1, sy1 = app.panel.rects["status"]
    assert (px0, py0, sx0, sx1, sy1) == (0, 0, 0, 800, 760) and py1 == sy0
    assert app.area.view_rect == (round(px1), round(sy1 - sy0), 800 - round(px1), round(sy0))
    assert app.scene.render.specular == "blinn"
    viewer_session.click_widget("render.specular=phong")
    assert app.scene.render.specular == "phong"
    np.testing.assert_array_equal(
        app.view_image(), window_headless.render(app.scene, size=app.area.view_size, camera=app.camera)
    )
    viewer_session.click_widget("render.shading=vertex")
    assert app.scene.render.shading == "vertex"
    viewer_session.click_widget("view.split")
    assert app.options.split
    viewer_session.click_widget("view.split")
    # the shininess log slider: dragging it right raises the exponent
    x0, y0, x1, y1 = viewer_session.widget_rect("objects[0].material.shininess")
    before = app.scene.objects[0].material.shininess
    viewer_session.drag((x0 + 0.5 * (x1 - x0), (y0 + y1) / 2), (x0 + 0.8 * (x1 - x0), (y0 + y1) / 2))
    assert app.scene.objects[0].material.shininess > before
    # a monochrome toggle turns a colour into one grey value
    viewer_session.click_widget("objects[0].material.kd:mono")
    kd = app.scene.objects[0].material.kd
    assert kd[0] == kd[1] == kd[2] == pytest.approx(np.mean((0.8, 0.4, 0.2)))
    # the camera does not move while the panel has the mouse
    assert app.orbit.camera == app.scene.camera


def test_mouse_orbit_pan_zoom_and_views(viewer_session, window_headless):
    app = viewer_session.open(make_scene(), panel=False)
    home = app.camera
    distance = app.orbit.distance
    viewer_session.drag((100, 120), (160, 100))
    orbited = app.camera
    assert orbited.eye != home.eye and orbited.target == home.target
    assert app.orbit.distance == pytest.approx(distance, rel=1e-12)
    viewer_session.drag((100, 120), (130, 120), button=K.MOUSE_RIGHT)
    assert app.camera.target != home.target
    app.input.on_scroll(0.0, 2.0)
    viewer_session.pump()
    assert app.orbit.distance == pytest.approx(distance * 0.81, rel=1e-9)
    # whatever the camera did, the frame is the headless render from that camera
    np.testing.assert_array_equal(
        app.view_image(), window_headless.render(app.scene, size=app.area.view_size, camera=app.camera)
    )
    app.input.on_key(ord("R"))
    viewer_session.pump()
    assert app.camera == home
    app.input.on_key(ord("F"))
    viewer_session.pump()
    covered = app.view_image()[..., 3] > 0
    rows, cols = np.nonzero(covered)
    assert rows.min() > 0 and cols.min() > 0 and rows.max() < 239 and cols.max() < 319  # whole object in view
    assert covered.mean() > 0.2


def test_focus_loss_mid_drag_ends_the_drag(viewer_session):
    app = viewer_session.open(make_scene(), panel=False)
    app.input.on_cursor_pos(100, 100)
    app.input.on_mouse_button(K.MOUSE_LEFT, K.PRESS)
    app.input.on_cursor_pos(120, 100)
    moved = app.camera
    app.input.on_focus(False)  # e.g. Alt+Tab: the release goes to another window
    app.input.on_cursor_pos(200, 150)
    viewer_session.pump()
    assert app.camera == moved and app.input.drag is None
    app.input.on_mouse_button(K.MOUSE_LEFT, K.RELEASE)  # a stray release is ignored
    app.input.on_focus(True)
    viewer_session.drag((100, 100), (110, 100))  # and the next drag works
    assert app.camera != moved


def test_xdotool_drag_and_key_reach_the_app(viewer_session):
    """Real X events (XTEST) through glfw's callbacks into the handlers."""
    assert shutil.which("xdotool"), "xdotool is not installed (scripts/setup.sh --test installs it)"
    app = viewer_session.open(make_scene(), panel=False)
    home = app.camera
    env = dict(os.environ, DISPLAY=viewer_session.display)

    def xdotool(*args):
        subprocess.run(["xdotool", *args], env=env, check=True, timeout=20)

    def pump_until(condition):
        for _ in range(400):
            viewer_session.pump()
            if condition():
                return True
            time.sleep(0.005)
        return False

    xdotool("mousemove", "--sync", "100", "120")
    xdotool("mousedown", "1")
    for x in (120, 140, 160):
        xdotool("mousemove", "--sync", str(x), "120")
    xdotool("mouseup", "1")
    assert pump_until(lambda: app.camera.eye != home.eye and app.input.drag is None)
    assert app.camera.target == home.target
    xdotool("key", "p")
    assert pump_until(lambda: app.scene.render.specular == "phong")


def test_keyboard_shortcuts(viewer_session):
    app = viewer_session.open(make_scene(), panel=False)
    o = app.options
    toggles = {"V": "split", "N": "vectors", "U": "uber", "M": "markers", "C": "continuous", "H": "help"}
    for key, attribute in toggles.items():
        before = getattr(o, attribute)
        app.input.on_key(ord(key))
        viewer_session.pump()
        assert getattr(o, attribute) != before, key
        app.input.on_key(ord(key))
        assert getattr(o, attribute) == before, key
    app.input.on_key(ord("P"))
    assert app.scene.render.specular == "phong"
    app.input.on_key(ord("B"))
    assert app.scene.render.specular == "blinn"
    app.input.on_key(ord("G"))
    assert app.scene.render.shading == "vertex"
    app.input.on_key(ord("1"))
    assert not app.scene.lights[0].enabled
    app.input.on_key(ord("2"))
    assert not app.scene.lights[1].enabled
    enabled = [light.enabled for light in app.scene.lights]
    app.input.on_key(ord("9"))  # no ninth light: nothing changes, and the status bar says why
    assert [light.enabled for light in app.scene.lights] == enabled
    assert app.messages[-1].text == f"no light 9: the scene has {len(enabled)} lights"
    app.input.on_key(K.KEY_F1)
    assert o.help
    app.input.on_key(K.KEY_ESCAPE)
    assert not o.help
    app.input.on_key(ord("Q"), mods=K.MOD_CONTROL)  # unsaved edits (G, 1, 2): it asks first
    assert not app.quit_requested and app.editor.quit_pending
    app.input.on_key(ord("Q"), mods=K.MOD_CONTROL)  # asked again: quits without saving
    assert app.quit_requested
    # the help overlay lists every shortcut handled above
    listed = " ".join(keys for keys, _ in K.help_rows())
    for key in list(toggles) + ["P", "B", "G", "R", "F", "S", "F5", "F12", "Esc", "Tab", "1 .. 9"]:
        assert key in listed, key


def test_help_overlay_is_drawn(viewer_session):
    app = viewer_session.open(make_scene())
    app.input.on_key(K.KEY_TAB)  # the help shows with the panel hidden too
    viewer_session.pump()
    plain = viewer_session.screen()
    app.input.on_key(K.KEY_F1)
    viewer_session.pump(2)
    assert (viewer_session.screen() != plain).any(axis=-1).mean() > 0.05


def test_screenshots_are_the_headless_render_and_written_atomically(viewer_session, window_headless, tmp_path):
    app = viewer_session.open(make_scene())
    viewer_session.drag((100, 120), (150, 100))  # a camera only the app has
    png, npy = app.screenshots.take(stem=str(tmp_path / "window"))
    image = np.load(npy)
    np.testing.assert_array_equal(image, window_headless.render(app.scene, size=(320, 240), camera=app.camera))
    from PIL import Image

    np.testing.assert_array_equal(np.asarray(Image.open(png)), display_pixels(image[..., :3]))
    # at a chosen resolution: rendered off screen by the same renderer
    app.options.screenshot_at_window_size = False
    app.options.screenshot_size = (200, 150)
    png, npy = app.screenshots.take(stem=str(tmp_path / "chosen"))
    np.testing.assert_array_equal(np.load(npy), window_headless.render(app.scene, size=(200, 150), camera=app.camera))
    # a window narrower than the scene's image widens the window's fov_y, not a chosen size's:
    # the screenshot is what `render --size 200x150` gives of the scene with the orbit's camera
    app.scene.render.size = (640, 240)
    viewer_session.pump()
    assert app.camera.fov_y > app.orbit.camera.fov_y
    png, npy = app.screenshots.take(stem=str(tmp_path / "wide"))
    np.testing.assert_array_equal(
        np.load(npy), window_headless.render(app.scene, size=(200, 150), camera=app.orbit.camera)
    )
    app.scene.render.size = (640, 480)
    # the S key writes into the chosen folder, with fresh names
    app.options.screenshot_dir = str(tmp_path)
    app.input.on_key(ord("S"))
    app.input.on_key(K.KEY_F12)
    shots = sorted(p for p in os.listdir(tmp_path) if p.startswith("screenshot-"))
    assert len(shots) == 4 and {os.path.splitext(p)[1] for p in shots} == {".png", ".npy"}
    # a path that cannot be written: a clear message, no file, the old file intact
    (tmp_path / "keep.png").write_bytes(b"precious")
    os.chmod(tmp_path, 0o500)
    try:
        if os.access(tmp_path, os.W_OK):  # root ignores permissions: use a missing folder instead
            stem = str(tmp_path / "missing" / "shot")
        else:
            stem = str(tmp_path / "keep")
        assert app.screenshots.take(stem=stem) is None
    finally:
        os.chmod(tmp_path, 0o700)
    assert "cannot write" in app.messages[-1].text and app.messages[-1].level == "error"
    assert (tmp_path / "keep.png").read_bytes() == b"precious"
    assert not any(p.startswith(".tmp-") for p in os.listdir(tmp_path))


def test_split_view_is_phong_left_and_blinn_right(viewer_session, window_headless):
    app = viewer_session.open(make_scene(), panel=False)
    app.input.on_key(ord("V"))
    viewer_session.pump()
    width = app.area.view_size[0]
    phong = window_headless.render(app.scene, size=app.area.view_size, specular="phong", camera=app.camera)
    blinn = window_headless.render(app.scene, size=app.area.view_size, specular="blinn", camera=app.camera)
    assert not np.array_equal(phong, blinn)
    image = app.view_image()
    left = int(round(0.5 * width))
    np.testing.assert_array_equal(image[:, :left], phong[:, :left])
    np.testing.assert_array_equal(image[:, left:], blinn[:, left:])
    status = build_status(app)
    assert status.programs == "phong/fragment, blinn/fragment"  # the status bar reads left to right
    # each object's line names both halves' programs, as the view shows them (it named the right half's alone)
    assert set(status.object_programs.values()) == {"ambient + diffuse + phong lobe | ambient + diffuse + blinn lobe"}
    # drag the divider to 3/4 of the width
    viewer_session.drag((left, 120), (0.75 * width, 120))
    assert app.options.divider == pytest.approx(0.75, abs=1e-9)
    assert app.camera == app.scene.camera  # the divider drag did not orbit
    image = app.view_image()
    split = int(round(0.75 * width))
    np.testing.assert_array_equal(image[:, :split], phong[:, :split])
    np.testing.assert_array_equal(image[:, split:], blinn[:, split:])


def test_vector_overlay_shows_the_terms_of_the_clicked_pixel(viewer_session):
    app = viewer_session.open(make_scene(), panel=False)
    plain = viewer_session.screen()
    row, col = 100, 150
    viewer_session.click(col + 0.5, row + 0.5, mods=K.MOD_CONTROL)  # the pixel's centre
    report = app.picking.report
    assert report is not None and report.front_facing and app.options.vectors
    assert app.camera == app.scene.camera  # a click does not orbit
    gpu = app.view_image()[row, col, :3]
    tolerance = frame_tolerance(app.scene)
    np.testing.assert_allclose(report.radiance, gpu, atol=tolerance, rtol=0)
    total = report.eye_attenuation * (report.ambient + sum(t.diffuse + t.specular for t in report.lights))
    np.testing.assert_allclose(total, report.radiance, rtol=1e-12, atol=1e-15)
    assert len(report.lights) == 2
    for t in report.lights:
        np.testing.assert_allclose(t.r, 2 * np.dot(report.n, t.l) * report.n - t.l, atol=1e-12)
        assert np.linalg.norm(t.h) == pytest.approx(1.0)
    # the vectors are drawn over the scene
    viewer_session.pump()
    assert (viewer_session.screen() != plain).any(axis=-1).sum() > 30


def test_error_view_heat_map(viewer_session):
    app = viewer_session.open(make_scene(), panel=False)
    plain = viewer_session.screen()
    app.errors.settle_s = 0.0
    app.options.error_scale = 1
    app.input.on_key(ord("E"))
    assert app.wait_for_error_view(timeout=60)
    stats = app.errors.stats()
    # away from silhouettes the GPU agrees with the reference within the frames tolerance
    assert stats.max_off_silhouette <= frame_tolerance(app.scene)
    assert 0 < stats.rms_error <= stats.max_error
    assert stats.error.shape == (240, 320)
    viewer_session.pump()
    assert (viewer_session.screen() != plain).any(axis=-1).mean() > 0.2  # the heat map is shown
    app.input.on_key(ord("E"))
    viewer_session.pump(2)
    assert np.array_equal(viewer_session.screen(), plain)


def test_error_view_reduced_in_a_narrow_window(viewer_session):
    """At 1/2 size in a window narrower than the scene's image (its camera widened), the GPU
    image compared is drawn from the window's camera, as the reference is: before, it was the
    orbit's own camera and the heat map read max 1.4 with both renderers agreeing."""
    app = viewer_session.open(make_scene(), panel=False)
    resize(viewer_session, (240, 240))
    assert app.camera.fov_y > app.orbit.camera.fov_y  # the window's camera is widened
    app.errors.settle_s = 0.0
    app.options.error_scale = 2
    app.input.on_key(ord("E"))
    assert app.wait_for_error_view(timeout=60)
    stats = app.errors.stats()
    assert stats.error.shape == (120, 120)
    assert stats.max_off_silhouette <= frame_tolerance(app.scene)
    app.input.on_key(ord("E"))


def test_minimise_tiny_and_resize_storm(viewer_session, window_headless):
    app = viewer_session.open(make_scene())
    app.area.on_framebuffer_size(0, 0)  # minimised: nothing to draw into
    assert app.frame() is False
    assert app.screenshots.take(stem="/nonexistent/x") is None
    resize(viewer_session, (1, 1))
    np.testing.assert_array_equal(app.view_image(), window_headless.render(app.scene, size=(1, 1), camera=app.camera))
    counts = None
    for k, size in enumerate([(320, 240), (200, 50), (3, 400), (1, 1), (333, 222)] * 4):
        resize(viewer_session, size)
        if k == 4:
            counts = live_gl_objects()
    assert live_gl_objects() == counts  # each size's target replaced, not added
    resize(viewer_session, (320, 240))
    check_against_reference(app)


def test_high_dpi_framebuffer_maps_the_cursor(viewer_session):
    app = viewer_session.open(make_scene(), panel=False)
    app.area.on_framebuffer_size(640, 480)  # as glfw reports on a 200% screen
    assert app.area.to_pixels(100.0, 50.0) == (200.0, 100.0)
    viewer_session.pump()
    assert app.area.view_size == (640, 480) and app.view.target.size == (640, 480)
    app.area.on_framebuffer_size(320, 240)
    viewer_session.pump()


def test_drop_mesh_and_scene_files(viewer_session, tmp_path):
    app = viewer_session.open(make_scene(), panel=False)
    mesh = os.path.join(os.path.dirname(SCENES), "meshes", "trefoil.obj")
    app.input.on_drop([mesh])
    app.loader.wait_for_load()
    assert [o.mesh for o in app.scene.objects] == [mesh] and len(app.scene.lights) == 2
    assert app.document.path is None and app.document.watcher.paths == set()
    viewer_session.pump()
    check_against_reference(app)
    assert app.view_image()[..., 3].mean() > 0.1  # fitted into view
    broken = tmp_path / "broken.obj"
    broken.write_text("v 0 0 0\nf 1 2 3\n")
    app.input.on_drop([str(broken)])
    app.loader.wait_for_load()
    assert [o.mesh for o in app.scene.objects] == [mesh]  # kept
    assert app.messages[-1].level == "error" and "broken.obj" in app.messages[-1].text
    app.input.on_drop([os.path.join(SCENES, "phong.toml")])
    app.loader.wait_for_load()
    assert app.document.path.endswith("phong.toml")
    app.input.on_drop([str(tmp_path / "notes.txt")])
    assert "not a scene" in app.messages[-1].text


SCENE_TOML = """
[camera]
eye = [0.0, 0.5, 3.5]

[ambient]
color = 0.05

[[lights]]
position = [2.0, 2.0, 3.0]

[[objects]]
mesh = "builtin:sphere"
"""


def test_scene_file_hot_reload(viewer_session, tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE_TOML)
    app = viewer_session.open(viewer.load_scene(str(path)), scene_path=str(path), panel=False)
    viewer_session.drag((100, 120), (150, 120))
    moved = app.camera
    before = app.view_image()

    def pump_until(condition):
        for _ in range(200):
            app.poll()
            app.loader.wait_for_load()
            viewer_session.pump()
            if condition():
                return True
            time.sleep(0.005)
        return False

    path.write_text(SCENE_TOML.replace("color = 0.05", "color = 0.4"))
    assert pump_until(lambda: app.scene.ambient == (0.4, 0.4, 0.4))
    assert app.camera == moved  # the file's camera did not change: the user's view stays
    assert not np.array_equal(before, app.view_image())
    check_against_reference(app)
    path.write_text(SCENE_TOML.replace('"builtin:sphere"', "12"))  # broken: the current scene stays
    assert pump_until(lambda: app.messages and app.messages[-1].level == "error")
    assert "objects[0].mesh" in app.messages[-1].text and str(path) in app.messages[-1].text
    assert app.scene.ambient == (0.4, 0.4, 0.4)
    path.write_text(SCENE_TOML.replace("eye = [0.0, 0.5, 3.5]", "eye = [0.0, 0.0, 5.0]"))
    assert pump_until(lambda: app.scene.camera.eye == (0.0, 0.0, 5.0))
    assert app.camera.eye == (0.0, 0.0, 5.0)  # a new camera in the file is adopted


def test_frame_time_and_fps_are_measured(viewer_session):
    app = viewer_session.open(make_scene())
    app.options.continuous = True
    viewer_session.pump(5)
    assert app.timer.last_ms is not None and app.timer.last_ms > 0
    assert len(app.clock.frame_times) >= 5 and app.clock.cpu_ms > 0
    assert app.needs_frame()
    app.options.continuous = False


def test_view_options_defaults():
    o = ViewOptions()
    assert not o.split and o.markers and o.panel and not o.error_view


def test_python_m_viewer_opens_a_window_and_quits(tmp_path):
    """The README's first command, as a user runs it: the window appears, Ctrl+Q closes it."""
    from app_harness import viewer_process, xdotool

    with viewer_process(["view", "--size", "320x240"], tmp_path) as (env, process):
        xdotool(env, "mousemove", "--sync", "100", "100")
        xdotool(env, "key", "ctrl+q")
        out, err = process.communicate(timeout=60)
    assert process.returncode == 0, err
    assert "Traceback" not in err


def test_view_with_an_unreachable_display_says_so_in_one_line(tmp_path):
    env = dict(os.environ, DISPLAY=":9999")  # no X server there
    r = subprocess.run(
        [sys.executable, "-m", "viewer", "view"], env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and ":9999" in lines[0] and "render" in lines[0], r.stderr


EGL_THEN_WINDOW = r"""
import numpy as np, viewer
from viewer.app.app import App
from viewer.app.window import GlfwWindow
scene = viewer.load_scene(viewer.io.scene_load.default_scene_path())
with viewer.HeadlessRenderer(size=(64, 48)) as headless:      # an EGL context, current
    before = headless.render(scene)
    window = GlfwWindow((64, 48), visible=True)               # GLX: the EGL one is detached
    app = App(window, scene, with_panel=False)
    app.frame()
    in_window = app.view_image()
    app.release()
    window.close()                                           # ... and re-attached here
    after = headless.render(scene)
assert np.array_equal(before, after) and np.array_equal(before, in_window), "frames differ"
print("ok")
"""


def test_a_process_that_rendered_headless_can_open_the_viewer_and_go_on(tmp_path):
    """Mesa kills a process that makes a GLX context current while an EGL one is (X BadAccess);
    the window detaches the EGL context and re-attaches it on close (in a subprocess, so a
    failure cannot take the test run down)."""
    from app_harness import private_display

    with private_display() as display:
        r = subprocess.run(
            [sys.executable, "-c", EGL_THEN_WINDOW],
            env=dict(os.environ, DISPLAY=display),
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tmp_path,
        )
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_a_4096_square_framebuffer_renders_like_the_headless_renderer(viewer_session, window_headless):
    """Issue 8: the largest size we promise for a window; X lets a window exceed the screen."""
    app = viewer_session.open(make_scene(), panel=False)
    try:
        resize(viewer_session, (4096, 4096))
        assert app.area.view_size == (4096, 4096) and app.view.target.size == (4096, 4096)
        image = app.view_image()
        np.testing.assert_array_equal(image, window_headless.render(app.scene, size=(4096, 4096), camera=app.camera))
        assert np.isfinite(image).all() and image[..., 3].mean() > 0.05
    finally:
        resize(viewer_session, (320, 240))
    check_against_reference(app)
