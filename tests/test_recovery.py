"""Recovery files (issue 28): the format read back, where they go, and the viewer keeping,
restoring, discarding and setting aside them in a real window (a private Xvfb), as well as
edits made to a placeholder while its file loads. The crash itself (SIGKILL) is
tests/test_recovery_window.py."""

from __future__ import annotations

import os
import shutil
import time

import pytest

import viewer
from viewer.app.document import recovery as R
from viewer.app.document.history import same_edits
from viewer.app.document.loading import LoadJob
from viewer.app.document.startup import placeholder_of
from viewer.inputs import as_scene
from viewer.io.scene_save import scene_toml

from app_harness import window_fixtures
from conftest import SCENES

TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


bench, _bench_checks = window_fixtures((900, 600))


def scene_copy(tmp_path, name="phong.toml"):
    path = tmp_path / name
    shutil.copy(os.path.join(SCENES, name), path)
    return path


def pump_until(bench, condition, what, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        bench.pump()
        if condition():
            return time.monotonic()
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for: {what}")


def crashed_with_edit(bench, path, edit):
    """An app on ``path`` given ``edit``, its recovery file written, then dropped as a crash
    drops it (released, never quit: release() leaves the file)."""
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    edit(app)
    app.editor.commit_edits()
    pump_until(bench, lambda: os.path.exists(R.recovery_path(str(path))), "the recovery file")
    bench.close_app()
    return R.recovery_path(str(path))


# -- the format ------------------------------------------------------------------------------


def test_the_format_reads_back_and_is_keyed_by_the_absolute_path(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    assert R.state_dir() == str(tmp_path / "state" / "phong-viewer" / "recovery")
    monkeypatch.delenv("XDG_STATE_HOME")
    assert R.state_dir() == os.path.expanduser("~/.local/state/phong-viewer/recovery")
    a, b = R.recovery_path("/x/scene.toml"), R.recovery_path("/y/scene.toml")
    assert a != b and os.path.basename(a).startswith("scene-") and a.endswith(".recovery.toml")
    base = {"mtime_ns": 1766376000123456789, "size": 12, "sha256": "ab" * 32}
    text = R.recovery_text("/x/scene.toml", base, '[render]\nspecular = "blinn"\n', ["/m/a b.ply"], written=0)
    path = tmp_path / "r.toml"
    path.write_text(text)
    back = R.read_recovery(str(path))
    assert (back.scene, back.base, back.written, back.meshes) == (
        "/x/scene.toml",
        base,
        "1970-01-01T00:00:00Z",
        ["/m/a b.ply"],
    )
    assert back.scene_text == '[render]\nspecular = "blinn"\n'
    path.write_text(text.split("# recovery.end")[0])  # cut short: refused whole
    with pytest.raises(ValueError, match="cut short"):
        R.read_recovery(str(path))


# -- in the window ---------------------------------------------------------------------------


def test_unsaved_edits_are_on_disk_within_two_seconds_as_the_text_ctrl_s_writes(bench, tmp_path):
    path = scene_copy(tmp_path)
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    recovery = R.recovery_path(str(path))
    bench.pump(5)
    assert not os.path.exists(recovery)  # nothing unsaved, nothing kept
    app.controls.set("objects[0].material.shininess", 64.0)
    app.editor.commit_edits()
    edited = time.monotonic()
    written = pump_until(bench, lambda: os.path.exists(recovery), "the recovery file")
    assert written - edited <= 2.0
    assert sorted(os.listdir(tmp_path)) == ["phong.toml"]  # nothing beside the user's file
    kept = R.read_recovery(recovery)
    assert kept.base == R.file_facts(str(path)) and kept.meshes == []
    app.controls.set("render.specular", "blinn")  # a second edit, a second write within 2 s
    app.editor.commit_edits()
    pump_until(
        bench, lambda: 'specular = "blinn"' in R.read_recovery(recovery).scene_text, "the second edit", timeout=2.0
    )
    kept = R.read_recovery(recovery).scene_text
    assert app.editor.save()
    assert path.read_text() == kept  # the text Ctrl+S writes
    assert not os.path.exists(recovery)  # and the save removed it


def test_the_recovery_text_is_what_ctrl_s_writes(bench, tmp_path):
    path = scene_copy(tmp_path)
    recovery = crashed_with_edit(bench, path, lambda app: app.controls.set("lights[0].color", (0.5, 1.0, 1.0)))
    kept = R.read_recovery(recovery).scene_text
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    assert app.editor.unsaved and app.editor.save()
    assert path.read_text() == kept


def test_a_restore_is_an_undo_step_and_discard_is_one_click(bench, tmp_path):
    path = scene_copy(tmp_path)
    original = path.read_text()
    crashed_with_edit(bench, path, lambda app: app.controls.set("objects[0].material.shininess", 64.0))
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    file_scene = viewer.load_scene(path)
    assert app.scene.objects[0].material.shininess == 64.0 and app.editor.unsaved and app._title.endswith(" *")
    line = app.messages[-1].text
    assert line.startswith("recovered unsaved edits from 20") and line.endswith(
        " UTC: objects[0].material.shininess (the panel's Discard or Ctrl+Z gives the file's)"
    )
    assert path.read_text() == original
    assert app.editor.undo() and same_edits(app.scene, file_scene) and not app.editor.unsaved  # its undo: the file
    assert app.editor.redo() and app.scene.objects[0].material.shininess == 64.0
    bench.click_widget("button:discard_recovered")
    assert same_edits(app.scene, file_scene) and not app.editor.unsaved
    assert "button:discard_recovered" not in app.panel.rects or not app.editor.unsaved
    bench.pump(2)
    assert not os.path.exists(R.recovery_path(str(path)))  # clean again: nothing to keep
    assert app.editor.undo() and app.scene.objects[0].material.shininess == 64.0  # discard is undoable


def test_a_recovery_file_that_does_not_load_is_set_aside_never_applied_half(bench, tmp_path):
    path = scene_copy(tmp_path)
    recovery = crashed_with_edit(bench, path, lambda app: app.controls.set("render.specular", "blinn"))
    text = open(recovery).read()
    with open(recovery, "w") as fh:  # a valid first edit, then a broken value
        fh.write(text.replace("shininess = 32.0", "shininess = -5.0", 1))
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    assert app.scene.render.specular == "phong" and not app.editor.unsaved and app.editor.history.undo_steps == 0
    error = [m for m in app.messages if m.level == "error"][-1].text
    assert error.startswith("recovery file not applied: ") and "shininess" in error and error.endswith(".bad")
    assert not os.path.exists(recovery) and os.path.exists(recovery + ".bad")


def test_a_recovery_file_whose_base_changed_on_disk_is_set_aside(bench, tmp_path):
    path = scene_copy(tmp_path)
    recovery = crashed_with_edit(bench, path, lambda app: app.controls.set("render.specular", "blinn"))
    path.write_text(path.read_text().replace("ks = 0.7", "ks = 0.6"))  # edited outside since
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    assert app.scene.render.specular == "phong" and app.scene.objects[0].material.ks == (0.6, 0.6, 0.6)
    assert "phong.toml changed on disk since" in [m for m in app.messages if m.level == "error"][-1].text
    assert os.path.exists(recovery + ".bad") and not app.editor.unsaved


def test_a_touched_but_unchanged_file_still_takes_its_recovery(bench, tmp_path):
    path = scene_copy(tmp_path)
    crashed_with_edit(bench, path, lambda app: app.controls.set("render.specular", "blinn"))
    os.utime(path, (1e9, 1e9))
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    assert app.scene.render.specular == "blinn" and app.editor.unsaved


def test_a_revert_and_a_clean_quit_remove_the_recovery_file(bench, tmp_path):
    path = scene_copy(tmp_path)
    recovery = crashed_with_edit(bench, path, lambda app: app.controls.set("render.specular", "blinn"))
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    assert app.editor.unsaved and app.editor.revert()
    bench.pump()
    assert not os.path.exists(recovery)
    app.controls.set("render.specular", "blinn")
    app.editor.commit_edits()
    pump_until(bench, lambda: os.path.exists(recovery), "the recovery file")
    app.request_quit()
    app.request_quit()  # asked, then quit without saving
    assert app.quit_requested
    bench.pump(3)  # the frames before the loop ends write nothing
    assert not os.path.exists(recovery)


def test_a_mesh_dropped_in_the_session_is_recovered_as_its_path(bench, tmp_path):
    path = scene_copy(tmp_path)
    mesh = tmp_path / "meshes" / "tetra.obj"
    mesh.parent.mkdir()
    mesh.write_text(TETRA)
    app = bench.open(viewer.load_scene(path), scene_path=str(path))
    app.input.on_drop([str(mesh)])
    app.loader.wait_for_load()
    assert app.document.path is None and app.scene.objects[0].mesh_file == str(mesh)
    app.controls.set("objects[0].material.shininess", 5.0)
    app.editor.commit_edits()
    recovery = R.recovery_path(str(mesh))  # keyed by the mesh the document shows
    pump_until(bench, lambda: os.path.exists(recovery), "the dropped mesh's recovery file")
    kept = R.read_recovery(recovery)
    assert kept.meshes == [str(mesh)] and kept.scene == str(mesh)
    bench.close_app()
    app = bench.open(as_scene(str(mesh)))  # `view tetra.obj` again
    assert app.editor.unsaved and app.scene.objects[0].material.shininess == 5.0
    assert app.scene.objects[0].geometry.face_count == 4


def test_placeholder_light_edits_are_kept_when_the_file_arrives(bench, tmp_path):
    path = scene_copy(tmp_path)
    app = bench.open(placeholder_of(viewer.load_scene(path)), scene_path=str(path))
    app.loader.show_while_loading(LoadJob("scene", str(path)))
    app.controls.set("lights[0].color", (1.0, 0.25, 0.25))  # while the file loads
    app.editor.commit_edits()
    app.loader.wait_for_load()
    bench.pump(2)
    assert len(app.scene.objects) == 2 and app.scene.lights[0].color == (1.0, 0.25, 0.25) and app.editor.unsaved
    assert app.messages[-1].text.startswith("kept the edits made while phong.toml loaded (lights)")
    assert app.editor.undo() and same_edits(app.scene, viewer.load_scene(path))


def test_placeholder_edits_are_refused_with_a_message_when_the_file_differs(bench, tmp_path):
    path = scene_copy(tmp_path)
    placeholder = placeholder_of(viewer.load_scene(path))
    path.write_text(path.read_text().replace("position = [-3.0, 2.0, 2.0]", "position = [3.0, 2.0, 2.0]"))
    app = bench.open(placeholder, scene_path=str(path))
    app.loader.show_while_loading(LoadJob("scene", str(path)))
    app.controls.set("lights[0].intensity", 2.0)
    app.editor.commit_edits()
    app.loader.wait_for_load()
    bench.pump(2)
    assert app.scene.lights[0].position == (3.0, 2.0, 2.0) and app.scene.lights[0].intensity == 1.0
    error = [m for m in app.messages if m.level == "error"][-1].text
    assert error.startswith("edits made while phong.toml loaded not kept (lights)")


def test_scene_toml_of_a_recovery_is_relative_to_the_scene(tmp_path):
    mesh = tmp_path / "m" / "tetra.obj"
    mesh.parent.mkdir()
    mesh.write_text(TETRA)
    scene = as_scene(str(mesh))
    assert 'mesh = "m/tetra.obj"' in scene_toml(scene, tmp_path / "s.toml")
