"""The workbench in a real window (a private Xvfb; llvmpipe through GLX), driven by real X
input from xdotool as a person would: edit a copy of a shipped scene in the panel and by
keys, save it, undo, drag a light in the view, save where it cannot be written.

The saved file is checked as text (exactly the edited lines changed, comments kept) and
as a scene: it loads equal to the viewer's and ``python -m viewer render`` of it gives
the viewer's screenshot .npy bit for bit (same driver, same shaders, float32 targets).
"""

from __future__ import annotations

import difflib
import os
import shutil
import subprocess
import time
from dataclasses import replace

import numpy as np

import viewer

from app_harness import render_cli, window_fixtures
from conftest import ROOT, SCENES

# A panel wide enough for a colour's three fields (the Xvfb screen is 1280 wide), and a 3D
# view wider than 4:3, so the viewer draws the scenes' own cameras (a narrower view widens fov_y).
WINDOW = (1240, 640)


bench, _bench_checks = window_fixtures(WINDOW)


def scene_copy(tmp_path, name: str):
    path = tmp_path / name
    shutil.copy(os.path.join(SCENES, name), path)
    return path


class X:
    """xdotool on the test's display; every call waits for the window to take the event."""

    def __init__(self, s):
        assert shutil.which("xdotool"), "xdotool is not installed (scripts/setup.sh --test installs it)"
        self.s = s
        self.env = dict(os.environ, DISPLAY=s.display)
        where = subprocess.run(
            ["xdotool", "getmouselocation"], env=self.env, capture_output=True, text=True, check=True, timeout=20
        ).stdout.split()  # "x:10 y:20 screen:0 window:..."
        self.at = (int(where[0][2:]), int(where[1][2:]))

    def __call__(self, *args):
        subprocess.run(["xdotool", *args], env=self.env, check=True, timeout=20)
        self.settle()

    def settle(self) -> None:
        self.s.settle_input()

    def until(self, condition, what: str) -> None:
        for _ in range(600):
            self.s.pump()
            if condition():
                return
            time.sleep(0.005)
        raise AssertionError(f"timed out waiting for: {what}")

    def move(self, x, y):
        at = (int(round(x)), int(round(y)))
        if at != self.at:  # xdotool 3.2016's --sync waits seconds for a move to where the pointer is
            self("mousemove", "--sync", *map(str, at))
            self.at = at

    def rect(self, key):
        """The widget's rectangle, scrolling the panel (the wheel over it) until it is on screen."""
        for _ in range(40):
            rects = self.s.app.panel.rects
            assert key in rects, f"widget {key!r} not in the panel: {sorted(rects)[:60]}"
            x0, y0, x1, y1 = rects[key]
            top, bottom = rects["panel"][1] + 20, rects["panel"][3] - 4
            if y0 >= top and y1 <= bottom:
                return rects[key]
            self.move(100, 300)
            self("click", "5" if y1 > bottom else "4")
        raise AssertionError(f"cannot scroll {key!r} into view")

    def click(self, key):
        x0, y0, x1, y1 = self.rect(key)
        self.move((x0 + x1) / 2, (y0 + y1) / 2)
        self("click", "1")

    def type_into(self, key, text, dx=None):
        """Ctrl+click a slider or drag field (imgui then takes typed text), type, Enter."""
        x0, y0, x1, y1 = self.rect(key)
        self.move(x0 + (dx if dx is not None else (x1 - x0) / 2), (y0 + y1) / 2)
        self("keydown", "ctrl")
        self("click", "1")
        self("keyup", "ctrl")
        self.until(lambda: self.s.app.panel.want_keyboard, f"{key} takes text")
        self("key", "ctrl+a")
        self("type", text)
        self("key", "Return")
        self.until(lambda: not self.s.app.panel.want_keyboard, f"{key} applied")

    def key_in_view(self, *keys):
        """Keys with the pointer over the 3D view (not a panel widget)."""
        x0, y0, x1, y1 = self.s.app.area.layout.view_window_rect
        self.move((x0 + x1) / 2, (y0 + y1) / 2)
        for key in keys:
            self("key", key)


def changed_lines(before: str, after: str) -> tuple[list[str], list[str]]:
    diff = list(difflib.ndiff(before.splitlines(), after.splitlines()))
    return [d[2:] for d in diff if d.startswith("- ")], [d[2:] for d in diff if d.startswith("+ ")]


def test_edit_save_undo_save_in_a_real_window(bench, tmp_path):
    path = scene_copy(tmp_path, "phong.toml")
    original = path.read_text()
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    app.options.screenshot_dir = str(tmp_path)
    x = X(bench)
    assert not app.editor.unsaved and not app._title.endswith("*")

    x.key_in_view("b")  # Blinn
    x.until(lambda: app.scene.render.specular == "blinn", "B switches to Blinn")
    x.type_into("objects[0].material.shininess", "64")
    x.until(lambda: app.scene.objects[0].material.shininess == 64.0, "shininess typed")
    x0, y0, x1, y1 = x.rect("lights[0].color")  # three fields, then a square swatch
    x.type_into("lights[0].color", "0.5", dx=(x1 - x0 - (y1 - y0)) / 6)  # the middle of R
    x.until(lambda: app.scene.lights[0].color == (0.5, 1.0, 1.0), "light colour typed")
    assert app.editor.unsaved and app.editor.history.undo_steps == 3  # three edits, three steps
    assert app._title == "Phong viewer: phong.toml *"

    x.key_in_view("ctrl+s")
    x.until(lambda: not app.editor.unsaved, "Ctrl+S saves")
    saved = path.read_text()
    removed, added = changed_lines(original, saved)
    assert removed == ['specular = "phong"', "shininess = 32.0"]
    assert sorted(added) == sorted(['specular = "blinn"', "shininess = 64.0", "color = [0.5, 1.0, 1.0]"])
    assert saved.startswith(
        "# Phong vs Blinn at the same shininess (32): compare blinn.toml.\n"
        "# Blinn's highlight is wider; shininess x4 roughly matches Phong's.\n"
    )
    assert not app._title.endswith("*")
    name = subprocess.run(
        ["xdotool", "search", "--name", "Phong viewer"], env=x.env, capture_output=True, text=True, timeout=20
    ).stdout.split()
    assert name  # the title the window manager sees carries no mark now
    assert (
        not subprocess.run(["xdotool", "getwindowname", name[0]], env=x.env, capture_output=True, text=True, timeout=20)
        .stdout.strip()
        .endswith("*")
    )

    loaded = viewer.load_scene(path)
    assert app.camera == app.orbit.camera and loaded == replace(app.scene, camera=app.camera)
    x.key_in_view("s")  # the viewer's screenshot
    x.until(lambda: app.screenshots.last is not None, "S writes a screenshot")
    shot = np.load(app.screenshots.last[1])
    np.testing.assert_array_equal(render_cli(path, app.area.view_size, tmp_path), shot)

    x.key_in_view("ctrl+z", "ctrl+z", "ctrl+z")
    x.until(lambda: app.editor.history.undo_steps == 0, "three undos")
    assert app.scene.render.specular == "phong" and app.editor.unsaved
    x.key_in_view("ctrl+shift+z")  # redo, then undo again
    x.until(lambda: app.scene.render.specular == "blinn", "redo")
    x.key_in_view("ctrl+z", "ctrl+s")
    x.until(lambda: not app.editor.unsaved, "saved after undo")
    assert path.read_text() == original  # byte for byte


def test_a_light_dragged_in_the_view_moves_in_the_saved_file(bench, tmp_path):
    path = scene_copy(tmp_path, "attenuation_plausible.toml")
    original = path.read_text()
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    before = app.scene.lights[1].position
    camera = app.camera
    start = app.area.layout.to_window(*viewer.app.input.picking.view_pixel(camera, app.area.view_size, before))
    x.move(*start)
    x("mousedown", "1")
    x.move(start[0] + 30, start[1] + 10)
    halfway = app.scene.lights[1].position
    assert halfway != before and app.input.light_drag is not None  # live, while dragging
    x.move(start[0] + 60, start[1] + 20)
    x("mouseup", "1")
    x.until(lambda: app.input.light_drag is None, "the drag ends")
    after = app.scene.lights[1].position
    assert app.camera == camera and app.editor.history.undo_steps == 1  # one drag, one step; no orbit
    seen = viewer.app.input.picking.view_pixel(camera, app.area.view_size, after)
    np.testing.assert_allclose(app.area.layout.to_window(*seen), (start[0] + 60, start[1] + 20), atol=1.0)
    x.key_in_view("ctrl+s")
    x.until(lambda: not app.editor.unsaved, "Ctrl+S saves")
    removed, added = changed_lines(original, path.read_text())
    assert removed == ["position = [1.2, 0.0, 0.5]"] and len(added) == 1 and added[0].startswith("position = [")
    assert viewer.load_scene(path).lights[1].position == after


def test_saving_into_a_missing_folder_is_one_line_and_writes_nothing(bench, tmp_path):
    path = scene_copy(tmp_path, "blinn.toml")
    original = path.read_bytes()
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    x.key_in_view("g")
    x.until(lambda: app.scene.render.shading == "vertex", "G switches to Gouraud")
    target = tmp_path / "missing" / "scene.toml"
    x.click("files.save_as")
    x.until(lambda: app.panel.want_keyboard, "the save-as field takes text")
    x("key", "ctrl+a")
    x("type", "--delay", "1", str(target))
    x("key", "Return")
    x.until(lambda: not app.panel.want_keyboard and app.editor.save_as_path == str(target), "path typed")
    x.key_in_view("ctrl+shift+s")
    x.until(
        lambda: app.panel.status.latest is not None and app.panel.status.latest.level == "error", "the failure is shown"
    )
    line = app.panel.status.latest.text
    assert "\n" not in line and str(target) in line and "does not exist" in line
    assert "status.latest" in app.panel.rects
    assert not (tmp_path / "missing").exists() and path.read_bytes() == original
    assert sorted(os.listdir(tmp_path)) == ["blinn.toml"]
    assert app.editor.unsaved and app.document.path == str(path)  # still the old file, still unsaved


def test_ctrl_shift_s_saves_as_while_the_path_is_still_being_typed(bench, tmp_path):
    """Type a path into "save as" and press Ctrl+Shift+S without leaving the field (found by
    the review: the field kept the keyboard and the chord did nothing). Plain keys still go
    to the field: the S typed in the path takes no screenshot."""
    path = scene_copy(tmp_path, "blinn.toml")
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    x.key_in_view("p")
    x.until(lambda: app.scene.render.specular == "phong", "P switches to Phong")
    target = tmp_path / "Saved as.toml"
    x.click("files.save_as")
    x.until(lambda: app.panel.want_keyboard, "the save-as field takes text")
    x("key", "ctrl+a")
    x("type", "--delay", "1", str(target))
    x.until(lambda: app.editor.save_as_path == str(target), "path typed")
    assert app.panel.want_keyboard and app.panel.status.last_screenshot is None
    x("key", "ctrl+shift+s")
    x.until(lambda: target.exists(), "Ctrl+Shift+S saves from inside the field")
    assert viewer.load_scene(target).render.specular == "phong"
    assert app.document.path == str(target) and not app.editor.unsaved


def test_ctrl_a_in_a_text_field_selects_all_when_ctrl_is_let_go_in_the_same_burst(bench, tmp_path):
    """Click "save as", press Ctrl+A, type: the field holds what was typed. GLFW on X11 hands
    a quick Ctrl+A over as A pressed, Ctrl released, A released in one poll (seen with
    xdotool on an idle viewer); imgui applied A and Ctrl's release in one frame, saw a plain
    A, and the typed text went into the old path (found in the trial). The events are fed
    in that order here, as the window gets them."""
    from viewer.app.input import keymap as K

    path = scene_copy(tmp_path, "blinn.toml")
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    v0, w0, v1, w1 = app.area.layout.view_window_rect
    x.move((v0 + v1) / 2, (w0 + w1) / 2)  # the new App has seen no pointer yet: move it in, then click
    x.click("files.save_as")
    x.until(lambda: app.panel.want_keyboard, "the save-as field takes text")
    left_ctrl, key_a = 341, ord("A")  # glfw's codes
    app.input.on_key(left_ctrl, 0, K.PRESS, 0)
    bench.pump()
    app.input.on_key(key_a, 0, K.PRESS, K.MOD_CONTROL)
    app.input.on_key(left_ctrl, 0, K.RELEASE, K.MOD_CONTROL)
    app.input.on_key(key_a, 0, K.RELEASE, 0)
    x.settle()
    for c in "new.toml":
        app.input.on_char(ord(c))
    x.settle()
    assert app.editor.save_as_path == "new.toml"
    app.input.on_char(ord("x"))  # Ctrl is up again: a plain key types
    x.settle()
    assert app.editor.save_as_path == "new.tomlx" and not app.panel.input_pending


def test_the_path_fields_span_the_panel(bench):
    """The save-as and load fields take the panel's whole width (found by the review: a path
    of 45 characters was cut at 0.65 of it, beside a label). Their right edge is the panel's
    content edge, and a 50-character path fits whole in a 1240-wide window's panel."""
    app = bench.open(viewer.load_scene(os.path.join(SCENES, "blinn.toml")))
    x = X(bench)
    imgui, style = app.panel.imgui, app.panel.imgui.get_style()
    panel = app.panel.rects["panel"]
    content_right = panel[2] - style.window_padding.x - style.scrollbar_size
    for key in ("files.save_as", "files.path"):
        x0, _, x1, _ = x.rect(key)
        assert x1 >= content_right - 1, (key, x1, content_right)
        assert x1 - x0 >= imgui.calc_text_size("x" * 50).x + 2 * style.frame_padding.x, key


def blinn_switched_to_phong(bench, tmp_path):
    """A copy of blinn.toml open in the window, P pressed: one unsaved edit."""
    path = scene_copy(tmp_path, "blinn.toml")
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    x.key_in_view("p")
    x.until(lambda: app.editor.unsaved, "P is an unsaved edit")
    return path, app, x


def test_quitting_with_unsaved_changes_asks_first(bench, tmp_path):
    _, app, x = blinn_switched_to_phong(bench, tmp_path)
    x.key_in_view("ctrl+q")
    x.until(lambda: app.editor.quit_pending and "button:cancel_quit" in app.panel.rects, "the question shows")
    assert not app.quit_requested
    bench.click_widget("button:cancel_quit")
    assert not app.editor.quit_pending and not app.quit_requested
    bench.window.glfw.set_window_should_close(bench.window.handle, True)  # the close button
    assert app.answer_close_button() and app.editor.quit_pending and not app.quit_requested
    bench.pump(2)
    bench.click_widget("button:quit_anyway")
    assert app.quit_requested


def test_revert_to_file_is_a_step_undo_can_take_back(bench, tmp_path):
    path, app, x = blinn_switched_to_phong(bench, tmp_path)
    x.click("button:revert")
    x.until(lambda: not app.editor.unsaved, "reverted")
    assert app.scene == viewer.load_scene(path)
    x.key_in_view("ctrl+z")
    x.until(lambda: app.scene.render.specular == "phong", "undo takes the revert back")
    assert app.editor.unsaved


def test_the_camera_typed_in_the_panel_is_checked_and_saved(bench, tmp_path):
    path = scene_copy(tmp_path, "attenuation_plausible.toml")
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    x.click("header:camera")
    x.until(lambda: "camera.fov_y" in app.panel.rects, "the Camera section opens")
    x.type_into("camera.fov_y", "30")
    x.until(lambda: app.orbit.camera.fov_y == 30.0, "fov_y typed")
    x.type_into("camera.far", "0.05")  # not beyond near (0.1): refused
    x.until(
        lambda: app.panel.status.latest is not None and "camera.far" in app.panel.status.latest.text,
        "the refusal is shown",
    )
    assert app.orbit.camera.far == 100.0 and not app.editor.unsaved  # a view change is not an edit
    x.key_in_view("ctrl+s")
    x.until(lambda: "saved" in app.panel.status.latest.text, "Ctrl+S saves")
    assert viewer.load_scene(path).camera == app.orbit.camera and "fov_y = 30.0" in path.read_text()


def test_an_edit_to_the_file_outside_the_viewer_is_an_undoable_step(bench, tmp_path):
    path = scene_copy(tmp_path, "blinn.toml")
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    path.write_text(path.read_text().replace("shininess = 32.0", "shininess = 8.0", 1))
    x.until(lambda: app.scene.objects[0].material.shininess == 8.0, "the file reloads")
    assert not app.editor.unsaved and app.editor.history.undo_steps == 1  # the file holds what is shown
    x.key_in_view("ctrl+z")
    x.until(lambda: app.scene.objects[0].material.shininess == 32.0, "undo")
    assert app.editor.unsaved


def test_a_dropped_mesh_saves_as_a_new_scene_beside_it(bench, tmp_path):
    mesh = tmp_path / "meshes" / "trefoil.obj"
    mesh.parent.mkdir()
    shutil.copy(os.path.join(ROOT, "assets", "meshes", "trefoil.obj"), mesh)
    app = bench.open(viewer.load_scene(os.path.join(SCENES, "blinn.toml")))
    x = X(bench)
    app.input.on_drop([str(mesh)])  # what glfw's drop callback passes
    app.loader.wait_for_load()
    assert app.document.path is None and not app.editor.unsaved
    x.key_in_view("ctrl+s")
    saved = tmp_path / "meshes" / "trefoil.toml"
    x.until(saved.exists, "Ctrl+S writes MESH.toml beside the mesh")
    text = saved.read_text()
    assert 'mesh = "trefoil.obj"' in text and "[camera]" in text and "[[lights]]" in text
    assert viewer.load_scene(saved) == replace(app.scene, camera=app.orbit.camera)
    assert app.document.path == str(saved) and app._title == "Phong viewer: trefoil.toml"


def test_a_directional_lights_handle_turns_it(bench, tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        '# a key light from above the camera\n[[lights]]\ntype = "point"\nposition = [2.0, 2.0, 3.0]\n\n'
        '[[lights]]\ntype = "directional"\ndirection = [0.3, -0.5, -1.0]\n\n'
        '[[objects]]\nmesh = "builtin:sphere"\n'
    )
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    light, before = app.scene.lights[1], app.scene.lights[1].direction
    center, radius = viewer.app.camera.scene_bounds(app.scene)
    handle = viewer.app.input.light_drag.marker_anchor(light, center, radius)
    start = app.area.layout.to_window(*viewer.app.input.picking.view_pixel(app.camera, app.area.view_size, handle))
    x.move(*start)
    x("mousedown", "1")
    x.move(start[0] + 20, start[1] - 25)
    x("mouseup", "1")
    x.until(lambda: app.input.light_drag is None, "the drag ends")
    direction = np.array(app.scene.lights[1].direction)
    assert abs(np.linalg.norm(direction) - 1.0) < 1e-12
    assert not np.allclose(direction, np.array(before) / np.linalg.norm(before))  # it turned
    x.key_in_view("ctrl+s")
    x.until(lambda: not app.editor.unsaved, "Ctrl+S saves")
    assert viewer.load_scene(path).lights[1].direction == tuple(direction)
    assert path.read_text().startswith("# a key light")
