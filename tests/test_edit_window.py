"""Edits in a real window (a private Xvfb, llvmpipe through GLX) driven by xdotool as a person
would, checked by the window's pixels and the files written: material edits on meshes with their
own materials (per part), saves that hold the values typed and leave every other character of
the file alone, Ctrl+S of a mesh that exists only in memory, the smooth toggle, refusals.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import replace

import numpy as np
import trimesh
from test_workbench_window import WINDOW, X, changed_lines, render_cli, scene_copy

import viewer
from viewer.inputs import BARE_MESH_MATERIAL, as_scene

from app_harness import window_fixtures
from conftest import ROOT
from material_fixtures import coloured_ply

bench, _bench_checks = window_fixtures(WINDOW)


def view_pixels(bench) -> np.ndarray:
    """The 3D view's part of the window as shown (uint8 RGB)."""
    bench.pump(2)
    x0, y0, x1, y1 = (int(round(v)) for v in bench.app.area.layout.view_window_rect)
    return bench.screen()[y0:y1, x0:x1].copy()


def textured_obj_copy(tmp_path):
    """textured_obj.toml and its meshes copied (scenes/ and meshes/ side by side, as shipped)."""
    (tmp_path / "scenes").mkdir()
    shutil.copytree(os.path.join(ROOT, "assets", "meshes"), tmp_path / "meshes")
    return scene_copy(tmp_path / "scenes", "textured_obj.toml")


def test_a_part_edit_on_a_file_material_mesh_draws_undoes_and_saves(bench, tmp_path):
    path = textured_obj_copy(tmp_path)
    original = path.read_text()
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    app.options.screenshot_dir = str(tmp_path)
    x = X(bench)
    obj = app.scene.objects[0]
    plinth = obj.drawables()[1][1]
    # the panel shows each part's material as drawn, not the scene's default (k_d 0.8)
    assert app.controls.get("objects[0].parts.plinth.kd").get() == plinth.kd == (0.3, 0.32, 0.36)
    assert app.controls.get("objects[0].parts.bricks.shininess").get() == 60.0
    before = view_pixels(bench)

    x.type_into("objects[0].parts.bricks.shininess", "4")
    x.until(lambda: app.scene.objects[0].drawables()[0][1].shininess == 4.0, "shininess typed")
    edited = view_pixels(bench)
    changed = np.any(edited != before, axis=2)
    assert changed.mean() > 0.05  # the bricks' highlight spread: many pixels
    assert app.scene.objects[0].drawables()[1][1] == plinth  # the other part is as it was
    assert app.editor.unsaved and app._title.endswith(" *") and app.editor.history.undo_steps == 1

    x.key_in_view("ctrl+z")
    x.until(lambda: not app.editor.unsaved, "Ctrl+Z undoes it")
    np.testing.assert_array_equal(view_pixels(bench), before)  # the same picture again
    assert not app._title.endswith("*")
    x.key_in_view("ctrl+shift+z")
    x.until(lambda: app.editor.unsaved, "redo")
    np.testing.assert_array_equal(view_pixels(bench), edited)

    x0, y0, x1, y1 = x.rect("objects[0].parts.plinth.kd")
    x.type_into("objects[0].parts.plinth.kd", "0.9", dx=(x1 - x0 - (y1 - y0)) / 6)  # the middle of R
    x.until(lambda: app.scene.objects[0].drawables()[1][1].kd == (0.9, 0.32, 0.36), "plinth k_d R typed")
    x.key_in_view("ctrl+s")
    x.until(lambda: not app.editor.unsaved, "Ctrl+S saves")
    saved = path.read_text()
    assert saved.startswith(original)  # every character of the file kept
    assert saved[len(original) :] == (
        "\n[objects.parts.bricks]\nshininess = 4.0\n\n[objects.parts.plinth]\nkd = [0.9, 0.32, 0.36]\n"
    )
    loaded = viewer.load_scene(path)
    assert loaded == replace(app.scene, camera=app.orbit.camera)
    assert [m for _, m in loaded.objects[0].drawables()] == [m for _, m in app.scene.objects[0].drawables()]
    x.key_in_view("s")
    x.until(lambda: app.screenshots.last is not None, "S writes a screenshot")
    np.testing.assert_array_equal(render_cli(path, app.area.view_size, tmp_path), np.load(app.screenshots.last[1]))


def test_an_edit_of_a_one_material_mesh_file_is_an_objects_material_override(bench, tmp_path, monkeypatch):
    mesh = coloured_ply(str(tmp_path))
    app = bench.open(as_scene(mesh))
    x = X(bench)
    before = view_pixels(bench)
    assert app.controls.get("objects[0].material.kd").get() == (1.0, 1.0, 1.0)  # the factor the colours multiply
    x.type_into("objects[0].material.shininess", "3")
    x.until(lambda: app.scene.objects[0].drawables()[0][1].shininess == 3.0, "shininess typed")
    drawn = app.scene.objects[0].drawables()[0][1]
    assert drawn.vertex_colors and app.editor.unsaved and app._title.endswith(" *")  # the colours stay
    assert np.any(view_pixels(bench) != before)
    x.key_in_view("ctrl+s")
    saved = tmp_path / "coloured.toml"
    x.until(saved.exists, "Ctrl+S writes MESH.toml beside the mesh")
    text = saved.read_text()
    assert 'materials = "file"' in text and "shininess = 3.0" in text and "kd =" not in text
    loaded = viewer.load_scene(saved)
    assert loaded.objects[0].drawables()[0][1] == drawn


def test_typing_0_9_saves_0_9_and_changes_nothing_else(bench, tmp_path):
    path = scene_copy(tmp_path, "phong.toml")
    original = path.read_text()
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    x0, y0, x1, y1 = x.rect("objects[0].material.kd")
    x.type_into("objects[0].material.kd", "0.9", dx=(x1 - x0 - (y1 - y0)) / 6)  # the middle of R
    x.until(lambda: app.scene.objects[0].material.kd[0] != 0.2, "k_d R typed")
    assert app.scene.objects[0].material.kd == (0.9, 0.3, 0.6)  # not float32's 0.8999999761581421
    x.type_into("objects[0].material.shininess", "40.1")
    x.until(lambda: app.scene.objects[0].material.shininess != 32.0, "shininess typed")
    assert app.scene.objects[0].material.shininess == 40.1
    x.key_in_view("ctrl+s")
    x.until(lambda: not app.editor.unsaved, "Ctrl+S saves")
    removed, added = changed_lines(original, path.read_text())
    assert removed == ["kd = [0.2, 0.3, 0.6]", "shininess = 32.0"]
    assert added == ["kd = [0.9, 0.3, 0.6]", "shininess = 40.1"]
    expected = original.replace("kd = [0.2, 0.3, 0.6]", "kd = [0.9, 0.3, 0.6]", 1).replace(
        "shininess = 32.0", "shininess = 40.1", 1
    )
    assert path.read_text() == expected  # every other character as it was
    assert "color = 0.03" in expected  # untouched, still one number


def type_text(x, key, text, dx):
    """X.type_into for text xdotool would take for an option (a leading '-')."""
    x0, y0, x1, y1 = x.rect(key)
    x.move(x0 + dx, (y0 + y1) / 2)
    x("keydown", "ctrl")
    x("click", "1")
    x("keyup", "ctrl")
    x.until(lambda: x.s.app.panel.want_keyboard, f"{key} takes text")
    x("key", "ctrl+a")
    x("type", "--", text)
    x("key", "Return")
    x.until(lambda: not x.s.app.panel.want_keyboard, f"{key} applied")


def test_a_negative_colour_is_refused_with_a_message(bench, tmp_path):
    path = scene_copy(tmp_path, "phong.toml")
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    x0, y0, x1, y1 = x.rect("objects[0].material.kd")
    type_text(x, "objects[0].material.kd", "-0.5", dx=(x1 - x0 - (y1 - y0)) / 6)
    x.until(
        lambda: app.panel.status.latest is not None and app.panel.status.latest.level == "error", "the refusal is shown"
    )
    assert "k_d diffuse" in app.panel.status.latest.text and ">= 0" in app.panel.status.latest.text
    assert app.scene.objects[0].material.kd == (0.2, 0.3, 0.6) and not app.editor.unsaved
    refusals = len([m for m in app.messages if m.level == "error"])
    x0, y0, x1, y1 = x.rect("objects[0].material.kd")
    start = (x0 + (x1 - x0 - (y1 - y0)) / 6, (y0 + y1) / 2)  # drag R left, well past 0
    x.move(*start)
    x("mousedown", "1")
    for step in range(1, 9):
        x.move(max(1, start[0] - 10 * step), start[1])
    x("mouseup", "1")
    x.settle()
    assert 0.0 <= app.scene.objects[0].material.kd[0] < 0.2  # it stopped at the last good value
    assert len([m for m in app.messages if m.level == "error"]) == refusals + 1  # said once for the drag


def test_near_beyond_far_names_near(bench, tmp_path):
    path = scene_copy(tmp_path, "phong.toml")
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    x = X(bench)
    x.click("header:camera")
    x.until(lambda: "camera.near" in app.panel.rects, "the Camera section opens")
    x.type_into("camera.near", "200")
    x.until(
        lambda: app.panel.status.latest is not None and app.panel.status.latest.level == "error", "the refusal is shown"
    )
    assert app.panel.status.latest.text.startswith("camera.near: must be less than far (100)")
    assert app.orbit.camera.near == 0.1


def annulus() -> trimesh.Trimesh:
    return trimesh.creation.annulus(r_min=0.5, r_max=1.0, height=0.5, sections=12)


def test_ctrl_s_after_show_trimesh_writes_a_scene_that_loads_and_draws_the_same(bench, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sphere = trimesh.creation.icosphere(2)
    app = bench.open(as_scene(sphere))
    x = X(bench)
    assert app._title == "Phong viewer: Trimesh in memory, 320 triangles"
    assert app.scene.objects[0].drawables()[0][1] == replace(BARE_MESH_MATERIAL)
    app.options.screenshot_dir = str(tmp_path)
    x.key_in_view("s")
    x.until(lambda: app.screenshots.last is not None, "S writes a screenshot")
    shot = np.load(app.screenshots.last[1])
    x.key_in_view("ctrl+s")
    saved = tmp_path / "trimesh.toml"
    x.until(saved.exists, "Ctrl+S writes trimesh.toml")
    assert sorted(f for f in os.listdir(tmp_path) if not f.startswith("screenshot")) == ["trimesh.ply", "trimesh.toml"]
    text = saved.read_text()
    assert 'mesh = "trimesh.ply"' in text and "<" not in text
    loaded = viewer.load_scene(saved)
    assert loaded == replace(app.scene, camera=app.orbit.camera)
    np.testing.assert_array_equal(render_cli(saved, app.area.view_size, tmp_path), shot)  # draws the same
    assert app._title == "Phong viewer: trimesh.toml" and not app.editor.unsaved


def click_clear_of_the_scroll_bar(x, key):
    """X.click, the panel scrolled until the widget is clear of its horizontal scroll bar too."""
    for _ in range(10):
        x0, y0, x1, y1 = x.rect(key)
        if y1 <= x.s.app.panel.rects["panel"][3] - 20:
            break
        x.move(100, 300)
        x("click", "5")
    x.move((x0 + x1) / 2, (y0 + y1) / 2)
    x("click", "1")


def test_the_smooth_toggle_shows_flat_faces_undoes_and_saves(bench, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    app = bench.open(as_scene(annulus()))
    x = X(bench)
    assert app.scene.objects[0].smooth
    before = view_pixels(bench)
    click_clear_of_the_scroll_bar(x, "objects[0].smooth")
    x.until(lambda: not app.scene.objects[0].smooth, "smooth turned off")
    flat = view_pixels(bench)
    assert np.any(flat != before) and app.editor.unsaved and app.editor.history.undo_steps == 1
    x.key_in_view("ctrl+z")
    x.until(lambda: app.scene.objects[0].smooth, "undo")
    np.testing.assert_array_equal(view_pixels(bench), before)
    x.key_in_view("ctrl+shift+z")
    x.until(lambda: not app.scene.objects[0].smooth, "redo")
    np.testing.assert_array_equal(view_pixels(bench), flat)
    x.key_in_view("ctrl+s")
    saved = tmp_path / "trimesh.toml"
    x.until(saved.exists, "Ctrl+S saves")
    assert "smooth = false" in saved.read_text()
    assert viewer.load_scene(saved) == replace(app.scene, camera=app.orbit.camera)


def test_picking_a_part_reports_the_material_drawn_there(bench, tmp_path):
    path = textured_obj_copy(tmp_path)
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    from viewer.app.input.picking import pick, surface_report

    w, h = app.area.view_size
    found = {}
    for py in range(h // 8, h, max(1, h // 40)):
        for px in range(w // 8, w, max(1, w // 40)):
            hit = pick(app.scene, app.camera, (w, h), (px + 0.5, py + 0.5))
            if hit is not None:
                report = surface_report(app.scene, app.camera, hit, app.features())
                found.setdefault(report.part, report)
        if len(found) == 2:
            break
    assert set(found) == {"bricks", "plinth"}
    plinth = app.scene.objects[0].drawables()[1][1]
    np.testing.assert_array_equal(found["plinth"].material.kd, plinth.kd)
    bricks = found["bricks"].material  # the map times the factor 1, at the point
    assert not np.allclose(bricks.kd, 1.0) and np.all(bricks.kd > 0.0)
