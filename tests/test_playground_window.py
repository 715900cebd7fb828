"""The shader writer's playground in a real window (a private Xvfb, real X input from
xdotool): a uniform added to the shader file gets a control, the control changes the
picture and Ctrl+S saves it to [uniforms]; u_time animates a window nobody touches and
stops when the shader no longer reads it; the editor pane marks a typed error at its line.
"""

from __future__ import annotations

import io
import os
import shutil
import time

import numpy as np
import pytest
from test_workbench_window import X

import viewer
from viewer import resources

from app_harness import window_fixtures

WINDOW = (1240, 640)  # a view wider than 4:3: the scene's own camera (see test_workbench_window.py)
SHADE = "frag_color = vec4(shade_surface(v_position, n), 1.0);"
GAIN = "uniform float u_gain = 1.0; // range 0 4"


bench, _bench_checks = window_fixtures(WINDOW, close_app=True)


def shipped_frag() -> str:
    with open(f"{resources.shader_dir()}/mesh.frag", encoding="utf-8") as fh:
        return fh.read()


def with_factor(declaration: str, factor: str) -> str:
    text = shipped_frag()
    text = text.replace('#include "material.glsl"\n', f'#include "material.glsl"\n\n{declaration}\n', 1)
    return text.replace(SHADE, f"frag_color = vec4(shade_surface(v_position, n) * {factor}, 1.0);")


SCENE = """# a playground scene
[render]
size = [640, 480]
background = [0.0, 0.0, 0.0]

[camera]
eye = [0.0, 0.0, 3.2]

[[lights]]
type = "point"
position = [2.0, 2.0, 3.0]

[[objects]]
mesh = "builtin:sphere"
[objects.material]
kd = [0.8, 0.4, 0.2]
ks = 0.5
"""


def open_playground(bench, tmp_path, frag: str | None = None):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "mesh.frag").write_text(frag if frag is not None else shipped_frag())
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    log = io.StringIO()
    app = bench.open(viewer.load_scene(path), scene_path=str(path), shader_dir=str(folder), log=log, frames=3)
    return app, folder / "mesh.frag", path, log


def pump_until(bench, condition, what: str, timeout: float = 10.0) -> float:
    start = time.perf_counter()
    while time.perf_counter() - start < timeout:
        bench.pump()
        if condition():
            return time.perf_counter() - start
        time.sleep(0.002)
    raise AssertionError(f"timed out waiting for: {what}")


def test_a_uniform_added_to_the_file_gets_a_control_that_changes_the_picture_and_saves(bench, tmp_path):
    app, frag, scene_path, log = open_playground(bench, tmp_path)
    before = app.view_image().copy()
    assert not [k for k in app.panel.rects if k.startswith("uniforms.")]  # a copy of the shipped one: no controls
    frag.write_text(with_factor(GAIN, "u_gain"))
    latency = pump_until(bench, lambda: "uniforms.u_gain" in app.panel.rects, "the u_gain control")
    print(f"reload-to-new-control latency: {latency * 1e3:.0f} ms (file written -> control in the panel)")
    np.testing.assert_array_equal(app.view_image(), before)  # the initializer, 1.0: the same picture
    assert not app.editor.unsaved

    x = X(bench)
    x.type_into("uniforms.u_gain", "0.5")
    assert app.scene.uniforms == {"u_gain": 0.5}
    half = app.view_image()
    covered = before[..., 3] == 1.0
    assert covered.sum() > 1000
    np.testing.assert_array_equal(half[covered][:, :3], before[covered][:, :3] * 0.5)  # 0.5 x is exact
    assert app.editor.unsaved and app._title.endswith("*")

    x.key_in_view("ctrl+s")
    text = scene_path.read_text()
    assert text.startswith(SCENE) and text[len(SCENE) :].strip() == "[uniforms]\nu_gain = 0.5"
    assert viewer.load_scene(scene_path).uniforms == {"u_gain": 0.5}
    assert not app.editor.unsaved and not app._title.endswith("*")

    # the value survives a reload that keeps the declaration's type, and undo covers it
    frag.write_text(with_factor(GAIN + "\nuniform float u_other = 1.0;", "u_gain * u_other"))
    pump_until(bench, lambda: "uniforms.u_other" in app.panel.rects, "the u_other control")
    assert app.scene.uniforms == {"u_gain": 0.5}
    np.testing.assert_array_equal(app.view_image(), half)
    x.key_in_view("ctrl+z")
    assert app.scene.uniforms == {}
    np.testing.assert_array_equal(app.view_image(), before)


def test_a_changed_type_leaves_the_value_out_until_it_comes_back(bench, tmp_path):
    app, frag, _, _ = open_playground(bench, tmp_path, with_factor(GAIN, "u_gain"))
    pump_until(bench, lambda: "u_gain" in app.playground.declared, "u_gain declared")
    assert app.playground.set_value("u_gain", 0.25)
    bench.pump()
    frag.write_text(with_factor("uniform vec3 u_gain = vec3(1.0);", "u_gain"))
    pump_until(bench, lambda: getattr(app.playground.declared.get("u_gain"), "type", "") == "vec3", "vec3 u_gain")
    assert app.scene.uniforms == {}  # a float does not fit a vec3: not used, not saved
    frag.write_text(with_factor(GAIN, "u_gain"))
    pump_until(bench, lambda: getattr(app.playground.declared.get("u_gain"), "type", "") == "float", "float again")
    assert app.scene.uniforms == {"u_gain": 0.25}


def test_u_time_animates_a_window_nobody_touches_and_stops_with_the_shader(bench, tmp_path):
    app, frag, _, log = open_playground(
        bench, tmp_path, with_factor("uniform float u_time;", "(0.75 + 0.25 * sin(8.0 * u_time))")
    )
    bench.pump(2)
    assert app.playground.animating
    first = app.view_image().copy()
    start = app.clock.frames
    bench.run_loop(until=lambda: app.clock.frames - start >= 6, timeout=15.0)  # no input at all
    assert app.clock.frames - start >= 6, f"{app.clock.frames - start} frames in 15 s"
    assert not np.array_equal(app.view_image(), first)  # the picture moved
    assert "u_time" not in log.getvalue()  # a built-in is never "unset"

    frag.write_text(shipped_frag())
    bench.run_loop(until=lambda: not app.playground.animating, timeout=5.0)
    assert not app.playground.animating
    frames = bench.run_loop(timeout=5.0, stop_when_idle=True)  # animating, it would draw for all 5 s
    assert len(frames) <= 3, f"{len(frames)} frames: still animating"


def test_an_unset_uniform_is_named_once_and_the_status_bar_says_what_is_off(bench, tmp_path):
    app, frag, _, log = open_playground(bench, tmp_path, with_factor("uniform float u_tint;", "u_tint"))
    bench.pump(3)
    assert log.getvalue().count("u_tint is 0: no value set") == 1
    status = app.panel.status
    assert status.latest.text == "u_tint is 0: no value set"
    assert "deferred shading off (mesh.frag edited)" in status.figures
    assert "note: deferred shading off: mesh.frag is not the shipped file" in log.getvalue()


def test_the_error_view_measures_your_shader_against_the_reference(bench, tmp_path):
    """u_tint = 0.5 halves the radiance: the relative error vs the float64 reference is 0.5
    wherever a pixel is lit, and the view says whose shader it measures."""
    app, frag, _, _ = open_playground(bench, tmp_path, with_factor("uniform float u_tint = 0.5;", "u_tint"))
    app.options.error_view = True
    assert bench.wait_for_error_view()
    bench.pump(2)
    stats = app.errors.stats()
    assert stats.max_error == pytest.approx(0.5, abs=1e-3), stats
    assert "your shader vs the reference: max 0.5" in app.panel.status.figures
    assert app.panel.status.custom_shader


def test_an_error_typed_in_the_editor_pane_is_marked_at_its_line_and_the_picture_stays(bench, tmp_path):
    from imgui_bundle import imgui_color_text_edit

    app, frag, scene_path, log = open_playground(bench, tmp_path, with_factor(GAIN, "u_gain"))
    bench.pump(2)
    good = app.view_image().copy()
    scene_text = scene_path.read_text()
    x = X(bench)
    x.click("button:editor")
    bench.pump(2)
    pane = app.panel.editor
    assert pane.open and pane.path == str(frag)
    x0, y0, x1, y1 = app.panel.rects["editor.text"]
    x.move((x0 + x1) / 2, (y0 + y1) / 2)
    x("click", "1")  # the pane takes the keyboard
    assert pane.focused and app.panel.want_keyboard
    line = next(i for i, text in enumerate(frag.read_text().splitlines(), start=1) if "void main()" in text) + 1
    pane.editor.set_cursor(imgui_color_text_edit.TextEditor.DocPos(line - 1, 0))  # the caret to main's first line
    x("type", "oops; ")
    assert pane.modified and frag.read_text() != pane.text
    attempts = app.reloader.attempts
    x("key", "ctrl+s")  # saves the file, not the scene
    assert frag.read_text() == pane.text and "oops; " in frag.read_text().splitlines()[line - 1]
    assert scene_path.read_text() == scene_text
    pump_until(bench, lambda: app.reloader.attempts > attempts, "the reload of the saved file")
    bench.pump(2)
    assert [(p, n) for p, n, _ in app.reloader.errors] == [(str(frag), line)]
    assert pane.marked == [line]
    assert f"mesh.frag:{line}: " in log.getvalue()
    np.testing.assert_array_equal(app.view_image(), good)  # the last good picture stays


def test_the_editor_pane_opens_an_ejected_copy_on_its_fragment_stage(bench, tmp_path):
    """`shaders --eject DIR` then `view --shader-dir DIR` (the README's way): the pane opens on
    mesh.frag, then offers mesh.vert and the includes (it opened frame.glsl, the first by name)."""
    folder = tmp_path / "ejected"
    shutil.copytree(resources.shader_dir(), folder)
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    app = bench.open(viewer.load_scene(path), scene_path=str(path), shader_dir=str(folder), log=io.StringIO())
    files = [os.path.basename(f) for f in app.playground.shader_files()]
    assert files[:3] == ["mesh.frag", "mesh.vert", "lighting.glsl"]
    X(bench).click("button:editor")
    bench.pump(2)
    assert app.panel.editor.path == str(folder / "mesh.frag")


def test_u_mouse_is_the_last_drag_position_in_view_pixels(bench, tmp_path):
    frag_text = with_factor("uniform vec2 u_mouse;", "1.0").replace(
        "frag_color = vec4(shade_surface(v_position, n) * 1.0, 1.0);", "frag_color = vec4(u_mouse / 1024.0, 0.0, 1.0);"
    )
    app, _, _, _ = open_playground(bench, tmp_path, frag_text)
    x0, y0, x1, y1 = app.area.layout.view_window_rect
    start, end = ((x0 + x1) / 2, (y0 + y1) / 2), ((x0 + x1) / 2 + 40, (y0 + y1) / 2 + 24)
    bench.drag(start, end)
    bench.pump(2)
    expected = tuple(float(v) for v in app.area.to_pixels(*end))
    assert app.playground.mouse == expected
    image = app.view_image()
    lit = image[..., 3] == 1.0
    assert lit.any()
    np.testing.assert_array_equal(image[lit][:, :2], np.broadcast_to(np.array(expected, "f4") / 1024.0, (lit.sum(), 2)))
