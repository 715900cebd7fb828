"""The viewer keeps the user informed, in a real window (a private Xvfb) running its own
event loop (App.run) with no input from the test unless it says so: background events
reach the screen, bursts of X input all arrive, the status bar stays pinned, overlays
stay inside the 3D view, the layout works from 640x480 up.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import threading
import time

import numpy as np
import pytest

import viewer
from viewer import resources
from viewer.app import app as app_module
from viewer.app.gl import overlays
from viewer.app.gl import present as present_module
from viewer.app.input import keymap as K
from viewer.app.ui.layout import STATUS_HEIGHT

from app_harness import window_fixtures
from conftest import SCENES

LAMBERT_BODY = "    return max(dot(n, l), 0.0);"


viewer_session, _window_checks = window_fixtures((640, 480), name="viewer_session", close_app=True, restore_size=True)


def resize(s, size) -> None:
    s.resize(size)


def make_scene():
    return viewer.scene_from_dict(
        {
            "camera": {"eye": [0.3, 0.4, 3.2]},
            "lights": [
                {"type": "point", "position": [2.0, 2.0, 3.0]},
                {"type": "directional", "direction": [1.0, -0.5, -0.6], "color": [0.3, 0.4, 0.7]},
            ],
            "objects": [{"mesh": "builtin:sphere", "material": {"kd": [0.8, 0.4, 0.2], "ks": 0.5, "shininess": 40.0}}],
        }
    )


def xdotool(s, *args):
    assert shutil.which("xdotool"), "xdotool is not installed (scripts/setup.sh --test installs it)"
    subprocess.run(["xdotool", *args], env=dict(os.environ, DISPLAY=s.display), check=True, timeout=30)


# -- background events reach the screen ---------------------------------------------------


def test_a_broken_save_reaches_the_status_bar_without_input(viewer_session, tmp_path):
    shaders = tmp_path / "shaders"
    shutil.copytree(resources.shader_dir(), shaders)
    log = io.StringIO()
    app = viewer_session.open(make_scene(), shader_dir=str(shaders), log=log)
    viewer_session.run_loop(stop_when_idle=True)  # settle: the loop is idle, waiting
    lighting = shaders / "lighting.glsl"
    broken = lighting.read_text().replace(LAMBERT_BODY, "    return max(dot(n, undeclared_thing), 0.0);", 1)
    line = next(i for i, t in enumerate(broken.splitlines(), start=1) if "undeclared_thing" in t)
    saved = {}

    def save():
        lighting.write_text(broken)
        saved["at"] = time.perf_counter()

    threading.Timer(0.2, save).start()
    frames = viewer_session.run_loop(
        until=lambda: bool(app.reloader.errors) and app.clock.last_draw_at > app.reloader.history[-1].at, timeout=30
    )
    assert app.reloader.errors, "the broken save was not seen"
    event = app.reloader.history[-1]
    shown = [
        (t, st)
        for t, st in frames
        if st is not None and st.latest is not None and st.latest.text.startswith(f"lighting.glsl:{line}: ")
    ]
    assert shown, [st.latest for _, st in frames if st is not None]
    # the first frame drawn after the reload attempt already shows it: no frame in between
    first_after = next(t for t, _ in frames if t >= event.at)
    assert shown[0][0] == first_after
    # each message names lighting.glsl:LINE, once (both stages include the file), on stderr too
    errors = app.reloader.errors
    assert {(os.path.basename(f), n) for f, n, _ in errors} == {("lighting.glsl", line)}, errors
    assert len(errors) == len(set(errors)) and "undeclared_thing" in errors[0][2]
    printed = [text for text in log.getvalue().splitlines() if text.startswith(f"{lighting}:{line}: ")]
    assert len(printed) == len(errors) == len(set(printed))
    latency = shown[0][0] - saved["at"]
    print(
        f"save -> status bar: {latency * 1e3:.1f} ms (save -> reload done {(event.at - saved['at']) * 1e3:.1f} ms,"
        f" of which the reload {event.seconds * 1e3:.1f} ms; then one frame)"
    )


def test_the_error_views_figures_appear_without_input(viewer_session):
    app = viewer_session.open(make_scene())
    app.errors.settle_s = 0.05
    app.input.on_key(ord("E"))
    frames = viewer_session.run_loop(until=lambda: app.panel.status.error_stats is not None, timeout=60)
    assert frames[-1][1].error_stats is not None
    assert frames[-1][1].error_stats.max_error < 1.0
    assert "vs reference: max" in frames[-1][1].figures  # shown in the status bar


def test_the_error_views_figures_fit_a_640_wide_status_bar_in_split_view(viewer_session):
    app = viewer_session.open(make_scene())
    app.errors.settle_s = 0.05
    app.options.split = True  # two variants named at the line's end
    app.input.on_key(ord("E"))
    viewer_session.run_loop(until=lambda: app.panel.status.error_stats is not None, timeout=60)
    figures = app.panel.status.figures
    summary = app.panel.status.error_stats.summary
    end = figures.index(summary) + len(summary)
    # imgui's default font is monospaced: the line's drawn width over its length is one character's
    x0, _, x1, _ = app.panel.rects["status.figures"]
    assert x0 + end * (x1 - x0) / len(figures) <= app.area.window_size[0], figures


def test_a_finished_background_load_appears_without_input(viewer_session):
    app = viewer_session.open(make_scene())
    app.loader.load(os.path.join(SCENES, "default.toml"))
    frames = viewer_session.run_loop(until=lambda: app.panel.status.scene_name == "default.toml", timeout=30)
    assert frames[-1][1].scene_name == "default.toml"
    assert viewer_session.window.title() == "Phong viewer: default.toml"


# -- bursts of input ---------------------------------------------------------------------


def _focus_path_field(s):
    app = s.app
    for _ in range(40):  # scroll the panel until the field is on screen
        s.pump()
        x0, y0, x1, y1 = app.panel.rects["files.path"]
        if y1 < app.area.window_size[1] - STATUS_HEIGHT - 4:
            break
        app.input.on_cursor_pos(50, 200)
        app.input.on_scroll(0.0, -3.0)
    xdotool(s, "mousemove", "--sync", "600", "100")  # a motion the new app sees, then to the field
    xdotool(s, "mousemove", "--sync", str(int((x0 + x1) / 2)), str(int((y0 + y1) / 2)))
    xdotool(s, "click", "1")
    s.run_loop(until=lambda: app.panel.want_keyboard, timeout=20)
    assert app.panel.want_keyboard, "the text field did not take the keyboard"


def test_a_burst_of_60_backspaces_all_arrive(viewer_session):
    app = viewer_session.open(make_scene())
    app.panel.load_path = "x" * 70
    _focus_path_field(viewer_session)
    # 5 ms apart (closer, X timestamps tie and glfw reads a press after a release as
    # auto-repeat); all queued while the app is not polling: they arrive as one burst
    xdotool(viewer_session, "key", "--delay", "5", "End", *["BackSpace"] * 60)
    frames = viewer_session.run_loop(until=lambda: app.panel.load_path == "x" * 10 and not app.panel.input_pending)
    viewer_session.run_loop(stop_when_idle=True)  # and nothing more comes
    assert app.panel.load_path == "x" * 10
    assert len(frames) >= 60  # imgui applies one press a frame: the loop kept drawing


def test_typing_at_20_ms_a_key_and_ctrl_a(viewer_session):
    app = viewer_session.open(make_scene())
    app.panel.load_path = "old text"
    _focus_path_field(viewer_session)
    xdotool(viewer_session, "key", "ctrl+a", "BackSpace")
    viewer_session.run_loop(until=lambda: app.panel.load_path == "", timeout=20)
    assert app.panel.load_path == ""
    typed = "assets/scenes/default"
    done = threading.Event()
    threading.Thread(
        target=lambda: (xdotool(viewer_session, "type", "--delay", "20", typed), done.set()), daemon=True
    ).start()
    viewer_session.run_loop(until=lambda: done.is_set() and app.panel.load_path == typed, timeout=30)
    viewer_session.run_loop(stop_when_idle=True)
    assert app.panel.load_path == typed
    assert app.scene.render.specular == "blinn"  # the letters went to the field, not the shortcuts


def test_enter_in_the_path_field_loads_it(viewer_session):
    app = viewer_session.open(make_scene())
    _focus_path_field(viewer_session)
    xdotool(viewer_session, "type", "--delay", "5", os.path.join(SCENES, "phong.toml"))
    xdotool(viewer_session, "key", "Return")
    viewer_session.run_loop(until=lambda: app.document.path is not None and app.loader.job is None, timeout=30)
    assert app.document.path == os.path.join(SCENES, "phong.toml")
    assert app.messages[-1].text == "scene phong.toml loaded"


# -- the status bar and the layout -----------------------------------------------------------


def test_the_status_bar_is_pinned_whatever_the_panel_scroll(viewer_session, tmp_path):
    app = viewer_session.open(make_scene())
    app.options.screenshot_dir = str(tmp_path)
    app.input.on_key(ord("S"))
    viewer_session.pump(2)
    before = dict(app.panel.rects)
    app.input.on_cursor_pos(50, 200)
    for _ in range(10):
        app.input.on_scroll(0.0, -5.0)
        viewer_session.pump()
    assert app.panel.rects["files.path"][1] < before["files.path"][1], "the panel did not scroll"
    for key in ("status", "status.figures", "status.latest", "status.where"):
        assert app.panel.rects[key][:2] == before[key][:2], key  # the text's width may change
    x0, y0, x1, y1 = app.panel.rects["status"]
    assert (x0, x1, y1) == (0, 640, 480) and y1 - y0 == STATUS_HEIGHT
    status = app.panel.status
    assert status.last_screenshot == os.path.join(str(tmp_path), os.path.basename(status.last_screenshot))
    assert os.path.isabs(status.last_screenshot) and os.path.exists(status.last_screenshot)
    assert status.gpu_ms is not None and "GPU -" not in status.figures


def test_the_status_bar_shows_the_gpu_time_of_the_last_draw_once_idle(viewer_session):
    # the viewer draws on change: its last draw's timer query must be read once it idles
    # (the ring of queries alone showed the draw two changes back, until the next change)
    app = viewer_session.open(make_scene())
    for split in (True, False, True):
        app.options.split = split
        app.clock.wake()
        viewer_session.run_loop(stop_when_idle=True)
        timer = app.timer
        newest = timer.queries[(timer.index - 1) % timer.RING].elapsed / 1e6
        assert not timer.unread and app.clock.gpu_ms == newest
        assert f"GPU {newest:.2f} ms" in app.panel.status.figures


def test_a_refusal_shows_in_the_status_bar(viewer_session):
    app = viewer_session.open(
        viewer.scene_from_dict(
            {
                "lights": [{"type": "point", "attenuation": "plausible", "coefficients": [1.0, 0.1, 0.0]}],
                "objects": [{"mesh": "builtin:sphere"}],
            }
        )
    )
    assert not app.controls.set("lights[0].coefficients", (0.0, 0.0, 0.0))
    viewer_session.pump()
    assert app.panel.status.latest.level == "error" and "must not all be zero" in app.panel.status.latest.text


def test_after_a_mesh_load_the_title_and_panel_name_the_mesh(viewer_session, tmp_path):
    import trimesh

    path = tmp_path / "tetra.obj"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    app = viewer_session.open(make_scene(), scene_path=os.path.join(SCENES, "default.toml"))
    assert viewer_session.window.title() == "Phong viewer: default.toml"
    app.loader.load(str(path))
    viewer_session.run_loop(until=lambda: app.loader.job is None and app.scene.objects[0].mesh == str(path))
    viewer_session.pump()
    assert viewer_session.window.title() == "Phong viewer: tetra.obj"
    assert app.panel.status.scene_name == "tetra.obj"
    assert "files.scene" in app.panel.rects


@pytest.mark.parametrize("size", [(640, 480), (700, 500), (800, 600), (1280, 800)])
def test_the_object_is_visible_beside_the_panel(viewer_session, size):
    app = viewer_session.open(viewer.load_scene(os.path.join(SCENES, "default.toml")))
    resize(viewer_session, size)
    assert app.area.window_size == size
    x0, y0, w, h = app.area.view_rect
    px0, py0, px1, py1 = app.panel.rects["panel"]
    assert x0 == round(px1) and w >= 0.5 * size[0] and y0 == STATUS_HEIGHT
    covered = app.view_image()[..., 3] > 0
    assert covered.mean() > 0.05
    rows, cols = np.nonzero(covered)
    # the objects are not cut off by the view's edges
    assert rows.min() > 0 and cols.min() > 0 and rows.max() < h - 1 and cols.max() < w - 1


def test_the_panel_keeps_its_share_through_resizes_without_a_drag(viewer_session):
    """At 1280 wide the panel's share is 460.8 units and imgui truncates a window's size to
    whole units: that 0.8 was taken for a drag of its edge, the width stuck at 460, and back
    at 640x480 the view was 180 units wide. Undragged, the panel follows the window."""
    app = viewer_session.open(make_scene())
    resize(viewer_session, (1280, 800))
    assert app.options.panel_share is None  # nobody dragged it
    assert app.area.view_rect[0] == round(app.panel.rects["panel"][2])
    resize(viewer_session, (640, 480))
    assert app.options.panel_share is None
    assert app.area.view_rect[2] >= 0.5 * 640 and app.area.view_rect[0] == round(app.panel.rects["panel"][2])


def test_the_panel_width_follows_a_drag_of_its_edge(viewer_session):
    app = viewer_session.open(make_scene())
    _, _, x1, _ = app.panel.rects["panel"]
    y = 200
    app.input.on_cursor_pos(x1 - 1, y)
    viewer_session.pump(2)
    app.input.on_mouse_button(K.MOUSE_LEFT, K.PRESS)
    viewer_session.pump()
    for k in range(1, 6):
        app.input.on_cursor_pos(x1 - 1 + 12 * k, y)
        viewer_session.pump()
    app.input.on_mouse_button(K.MOUSE_LEFT, K.RELEASE)
    viewer_session.pump(2)
    assert app.area.panel_width == pytest.approx(x1 + 60, abs=2)
    assert app.options.panel_share == app.area.panel_width / app.area.window_size[0]  # kept as a share of the window
    assert app.area.view_rect[0] == round(app.panel.rects["panel"][2])
    assert app.orbit.camera == app.scene.camera  # the drag went to the panel, not the orbit


# -- overlays stay in the 3D view -------------------------------------------------------------


def test_no_overlay_pixel_is_drawn_in_the_panel_or_the_status_bar(viewer_session, monkeypatch):
    scene = make_scene()
    # lights to the left and below the view: their markers and labels would fall on the UI
    scene.lights += [
        viewer.scene_from_dict(
            {"lights": [{"type": "point", "position": p}], "objects": [{"mesh": "builtin:sphere"}]}
        ).lights[0]
        for p in ([-2.5, 0.3, 0.5], [-3.2, -1.0, 0.0], [0.0, -1.6, 1.0])
    ]
    app = viewer_session.open(scene)
    app.controls.set("render.specular", "phong")
    app.options.split, app.options.divider = True, 0.0  # the divider on the view's left edge
    viewer_session.pump(4)
    frozen = app_module.build_status(app)  # the status bar's figures would change between frames
    monkeypatch.setattr(app_module, "build_status", lambda _app: frozen)
    viewer_session.pump(4)
    with_overlays = viewer_session.screen()
    # the same frame without any overlay (the panel unchanged: no option is toggled)
    monkeypatch.setattr(app, "labels", lambda: [])
    monkeypatch.setattr(present_module.overlays, "world_segments", lambda *a: np.zeros((0, 7), "f4"))
    monkeypatch.setattr(present_module.overlays, "divider_segment", lambda *a: None)
    app.clock.wake()
    viewer_session.pump(4)
    without = viewer_session.screen()
    ui = np.zeros(with_overlays.shape[:2], dtype=bool)
    px0, py0, px1, py1 = (int(round(v)) for v in app.panel.rects["panel"])
    ui[py0:py1, px0:px1] = True
    sx0, sy0, sx1, sy1 = (int(round(v)) for v in app.panel.rects["status"])
    ui[sy0:sy1, sx0:sx1] = True
    changed = (with_overlays != without).any(axis=-1)
    assert changed[~ui].any(), "the markers drew nothing at all"
    assert not changed[ui].any(), np.argwhere(changed & ui)[:5]
    # and the lights do project into the panel: this checks clipping, not luck
    from viewer.app.ui.layout import project

    inside_panel = [
        p
        for p in (
            project(app.camera, app.area.layout, light.position) for light in app.scene.lights if light.type == "point"
        )
        if p is not None and p[0] < px1
    ]
    assert inside_panel


def test_every_light_in_the_default_scene_is_labelled(viewer_session):
    # its directional light's arrow starts left of the view: the label goes to the arrow's head
    app = viewer_session.open(viewer.load_scene(os.path.join(SCENES, "default.toml")))
    labelled = {text for *_, text in app.labels()}
    assert "L2" in labelled, labelled
    x0, y0, x1, y1 = app.area.layout.view_window_rect
    assert all(x0 <= x < x1 and y0 <= y < y1 for x, y, *_ in app.labels())


def test_a_label_near_the_views_right_edge_is_not_cut_off(viewer_session):
    app = viewer_session.open(make_scene())
    x0, y0, x1, y1 = app.area.layout.view_window_rect
    from viewer.app.ui.layout import project

    # a point light whose marker lands a few units left of the view's right edge
    edge = next(
        p
        for p in ([k, 0.0, 0.0] for k in np.arange(0.5, 4.0, 0.005))
        if x1 - 6 <= project(app.camera, app.area.layout, np.array(p))[0] < x1
    )
    assert app.controls.set("lights[0].position", tuple(edge))
    viewer_session.pump()
    ((x, y, _, text),) = [label for label in app.labels() if label[3] == "L1"]
    bx0, _, bx1, _ = overlays.label_box(x, y, text)
    assert x0 <= bx0 and bx1 <= x1, (bx0, bx1, x1)


def test_vector_labels_never_overlap(viewer_session):
    app = viewer_session.open(make_scene())
    app.controls.set("render.specular", "phong")
    # the highlight of light 1 on the sphere: there n and h, and v and r, nearly coincide
    w, h = app.area.view_size
    image = app.view_image()
    row, col = np.unravel_index(int(np.argmax(image[..., :3].sum(axis=-1))), image.shape[:2])
    assert app.picking.pick_at(col + 0.5, row + 0.5)
    viewer_session.pump(2)
    labels = app.labels()
    boxes = [overlays.label_box(x, y, text) for x, y, _, text in labels]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not (a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]), (labels, a, b)
    assert {"n", "v", "l1", "r1", "h1"} <= {text for *_, text in labels}


# -- lights and orbit ------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["point", "directional"])
def test_a_new_light_lights_the_view_and_opens_its_section(viewer_session, kind):
    scene = make_scene()
    for light in scene.lights:
        light.enabled = False
    app = viewer_session.open(scene)
    dark = app.view_image()
    app.add_light(kind)
    viewer_session.pump(2)
    lit = app.view_image()
    covered = dark[..., 3] > 0
    assert lit[covered][:, :3].mean() > dark[covered][:, :3].mean() + 0.1
    index = len(app.scene.lights) - 1
    assert f"lights[{index}].color" in app.panel.rects  # its section is open
    assert app.panel.status.latest.text == f"light {index + 1} added ({kind})"
    if kind == "point":
        from viewer.app.ui.layout import project

        x, y = project(app.camera, app.area.layout, app.scene.lights[index].position)
        vx0, vy0, vx1, vy1 = app.area.layout.view_window_rect
        assert vx0 < x < vx1 and vy0 < y < vy1  # its marker shows
    app.remove_light(0)
    viewer_session.pump()
    assert app.panel.status.latest.text == f"light 1 removed ({index} left)"


def test_orbit_speed_scales_a_drag(viewer_session):
    app = viewer_session.open(make_scene(), panel=False)

    def turn_after_drag(pixels):
        app.orbit.reset()
        viewer_session.pump()
        before = np.subtract(app.camera.eye, app.camera.target)
        viewer_session.drag((100, 200), (100 + pixels, 200), steps=8)
        after = np.subtract(app.camera.eye, app.camera.target)
        # the yaw about up (+y): the angle between the offsets' horizontal parts
        return abs(np.degrees(np.arctan2(after[0], after[2]) - np.arctan2(before[0], before[2])))

    assert turn_after_drag(200) == pytest.approx(45.8, abs=1.0)  # 200 px * 0.004 rad at speed 1
    app.options.orbit_speed = 0.5
    assert turn_after_drag(200) == pytest.approx(22.9, abs=1.0)
