"""A scene or mesh named on the viewer's command line: the window opens on a placeholder (the
file's background, camera and lights, no objects) and the file loads through the window's
own loading path, with its progress; a fault that is cheap to find still ends the command
with its one line before any window; a mesh that fails later leaves the placeholder with
the error; screenshots asked for meanwhile are of the loaded scene; the placeholder is
never saved over the file, and hot reload of the file works from it."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from dataclasses import replace

import numpy as np
import pytest

import viewer
from viewer.app.document.loading import LoadJob
from viewer.app.document.startup import check_scene_file, start_loading
from viewer.app.events import EventQueue
from viewer.app.ui.status import build_status
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.errors import SceneError
from viewer.inputs import as_scene
from viewer.io.ply import write_binary_ply
from viewer.renderer import HeadlessRenderer
from viewer.renderer.policy import SOFTWARE

from app_harness import StageGate, private_display, session, viewer_process, xdotool

BACKGROUND = (0.1, 0.2, 0.3)
TORUS_TOML = (
    "[render]\nbackground = [0.1, 0.2, 0.3]\n[camera]\neye = [0.0, 1.6, 3.2]\n"
    '[[lights]]\ntype = "point"\nposition = [2.0, 3.0, 3.0]\n[[objects]]\nmesh = "torus.ply"\n'
)


@pytest.fixture(scope="module")
def torus_file(tmp_path_factory):
    """A 262,144-face torus PLY and a scene file naming it."""
    folder = tmp_path_factory.mktemp("startup")
    positions, faces = torus_arrays(512, 256)
    write_binary_ply(str(folder / "torus.ply"), positions, faces)
    (folder / "torus.toml").write_text(TORUS_TOML)
    return folder


@pytest.fixture(scope="module")
def viewer_session():
    with session((640, 480)) as s:  # the status bar fits (it shows the load's progress)
        yield s


def write(folder, name, text):
    path = folder / name
    path.write_text(text)
    return str(path)


# -- what is checked before the window opens ------------------------------------------------

BAD_SCENES = {
    "missing.toml": '[[objects]]\nmesh = "nothere.ply"\n',
    "missing_file_materials.toml": '[[objects]]\nmesh = "nothere.obj"\nmaterials = "file"\n',
    "builtin.toml": '[[objects]]\nmesh = "builtin:spher"\n',
    "field.toml": '[render]\nsize = [1, 2, 3]\n[[objects]]\nmesh = "builtin:sphere"\n',
    "suffix.toml": '[[objects]]\nmesh = "notes.txt"\n',
    "syntax.toml": '[[objects]\nmesh = "builtin:sphere"\n',
}


@pytest.mark.parametrize("name", sorted(BAD_SCENES))
def test_a_cheap_fault_gives_the_same_error_as_a_full_load(tmp_path, name):
    (tmp_path / "notes.txt").write_text("not a mesh")
    path = write(tmp_path, name, BAD_SCENES[name])
    with pytest.raises(SceneError) as full:
        viewer.load_scene(path)
    with pytest.raises(SceneError) as cheap:
        start_loading(path)
    assert str(cheap.value) == str(full.value)


def test_the_check_reads_no_mesh_file(tmp_path):
    broken = tmp_path / "broken.ply"
    broken.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n")
    path = write(tmp_path, "scene.toml", '[[objects]]\nmesh = "broken.ply"\n[[objects]]\nmesh = "builtin:cube"\n')
    scene = check_scene_file(path)  # the broken file is found when it is read, in the background
    assert scene.objects[0].geometry is None and scene.objects[0].mesh_file == str(broken)
    with pytest.raises(SceneError, match="objects\\[0\\].mesh"):
        viewer.load_scene(path)


def test_a_missing_mesh_on_the_command_line_is_one_line_and_no_window(tmp_path):
    path = write(tmp_path, "missing.toml", BAD_SCENES["missing.toml"])
    with private_display() as display:
        r = subprocess.run(
            [sys.executable, "-m", "viewer", "view", path],
            env=dict(os.environ, DISPLAY=display),
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [
        f"error: {path}: objects[0].mesh: {tmp_path}/nothere.ply: mesh file not found"
    ]


def test_a_load_computes_the_new_scenes_bounds_in_its_thread(tmp_path, monkeypatch):
    """The window's first frame of a loaded scene asks for its bounds (light markers, fit):
    the pass over its vertices was made by the loading thread, not in that frame."""
    from viewer.app import camera

    path = write(
        tmp_path,
        "s.toml",
        '[[objects]]\nmesh = "builtin:sphere_fine"\n[[objects]]\nmesh = "builtin:cube"\ntranslate = [2.0, 0.0, 0.0]\n',
    )
    job = LoadJob("scene", path)
    assert job.done.wait(60) and job.error is None
    calls = []
    compute = camera._bounds
    monkeypatch.setattr(camera, "_bounds", lambda scene: calls.append(scene) or compute(scene))
    center, radius = camera.scene_bounds(job.result)
    assert calls == []
    expected = compute(job.result)
    assert np.array_equal(center, expected[0]) and radius == expected[1]


def test_bounds_of_untransformed_meshes_are_the_transformed_pass_bit_for_bit():
    """An object with the identity transform skips the product p M^T + t (exact: p 1 + 0 = p)
    and takes its box from the mesh's cached bounds: the same float64 numbers."""
    from viewer.app import camera

    scene = viewer.scene_from_dict(
        {"objects": [{"mesh": "builtin:torus"}, {"mesh": "builtin:sphere", "scale": 0.5, "translate": [1.5, 0.2, 0.0]}]}
    )
    points = [o.geometry.positions @ o.model_matrix()[:3, :3].T + o.model_matrix()[:3, 3] for o in scene.objects]
    low = np.min([p.min(axis=0) for p in points], axis=0)
    high = np.max([p.max(axis=0) for p in points], axis=0)
    center = (low + high) / 2.0
    radius = max(float(np.sqrt(((p - center) ** 2).sum(axis=1).max())) for p in points)
    got = camera._bounds(scene)
    assert np.array_equal(got[0], center) and got[1] == radius
    alone = viewer.scene_from_dict({"objects": [{"mesh": "builtin:torus"}]})
    p = points[0]
    c = (p.min(axis=0) + p.max(axis=0)) / 2.0
    assert np.array_equal(camera._bounds(alone)[0], c)
    assert camera._bounds(alone)[1] == float(np.sqrt(((p - c) ** 2).sum(axis=1).max()))


def test_a_job_finished_before_the_window_still_reports(tmp_path):
    job = LoadJob("scene", write(tmp_path, "s.toml", '[[objects]]\nmesh = "builtin:cube"\n'))
    assert job.done.wait(60)
    events = EventQueue()
    job.notify(events)
    assert [(e.kind, e.payload) for e in events.drain()] == [("load", job)]


# -- in the window ----------------------------------------------------------------------------------


def open_loading(s, source, **kwargs):
    placeholder, job = start_loading(source)
    app = s.open(placeholder, scene_path=placeholder.path, frames=0, **kwargs)
    app.loader.show_while_loading(job)
    return app, job


def exact_image(app):
    with HeadlessRenderer(ctx=app.ctx) as headless:
        return headless.render(app.scene, size=app.area.view_size, camera=app.camera, features=app.features())


def test_the_window_shows_the_placeholder_with_progress_then_the_scene(
    viewer_session, torus_file, tmp_path, monkeypatch
):
    """The app's own loop draws the frames; the reading thread waits at each of its stages
    until the window has drawn frames in it, so a window that waited for the load would
    stop the load itself (and fail here, with no timing involved)."""
    gate = StageGate(monkeypatch, frames=2)
    frames_in = gate.frames_in
    s = viewer_session
    scene_file = str(torus_file / "torus.toml")
    text_before = open(scene_file).read()
    # the torus counts as big: a "drawing" frame
    app, job = open_loading(s, scene_file, policy=replace(SOFTWARE, stand_in_above_faces=100_000))
    placeholder_views, labels, shots, saved = [], [], [], []

    def after_frame():
        status = app.panel.status
        stage = status.loading_stage if status.loading else None
        if app.document.placeholder is not None and stage in ("reading", "normals", "drawing"):
            placeholder_views.append(app.view.target.read())
            labels.append((status.scene_name, [text for *_, text in app.labels()]))
            if not shots:
                shots.append(app.screenshots.take(str(tmp_path / "early")))
                saved.append(app.editor.save())
        gate.drawn(stage)
        return app.loader.job is None and app.document.placeholder is None

    s.run_loop(until=after_frame, timeout=180)
    assert frames_in["reading"] >= 2 and frames_in["normals"] >= 2, frames_in
    # a big mesh's first draw is announced by a frame of its own, still of the placeholder
    assert frames_in["drawing"] == 1 and labels[-1][1] == ["loading torus.toml: drawing"], (frames_in, labels[-1])
    # the placeholder: the file's background, nothing covered; the view says what it waits for
    for image in placeholder_views:
        np.testing.assert_array_equal(image[..., :3], np.broadcast_to(np.float32(BACKGROUND), image[..., :3].shape))
        assert not image[..., 3].any()
    assert labels[0][0] == "torus.toml" and labels[0][1][0].startswith("loading torus.toml: ")
    # a screenshot asked for meanwhile waits, a save is refused and the file is untouched
    assert shots == [None] and saved == [False] and open(scene_file).read() == text_before
    assert app.scene.objects[0].geometry.face_count == 262_144
    assert app.scene.camera == viewer.load_scene(scene_file).camera
    s.pump()
    exact = exact_image(app)
    assert exact[..., 3].any()  # the torus covers pixels: not the placeholder
    np.testing.assert_array_equal(np.load(tmp_path / "early.npy"), exact)
    assert os.path.exists(tmp_path / "early.png") and app.screenshots.deferred is None
    np.testing.assert_array_equal(app.view_image(), exact)
    # the file's scene starts the history: nothing to undo back to the placeholder, nothing unsaved
    assert not app.editor.unsaved and not app.editor.undo() and app.scene.objects
    assert app.ctx.error == "GL_NO_ERROR"


def test_a_mesh_that_fails_keeps_the_placeholder_and_a_fixed_file_reloads(viewer_session, tmp_path):
    broken = tmp_path / "broken.ply"
    broken.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n")
    text = TORUS_TOML.replace("torus.ply", "broken.ply")
    scene_file = write(tmp_path, "scene.toml", text)
    s = viewer_session
    app, job = open_loading(s, scene_file)
    assert app.screenshots.take(str(tmp_path / "shot")) is None  # waits for the file's scene
    s.run_loop(until=lambda: app.loader.job is None, timeout=60)
    assert app.document.placeholder == scene_file and app.scene.objects == []
    error = app.messages[-1]
    assert error.level == "error" and "objects[0].mesh" in error.text and "broken.ply" in error.text
    assert any("screenshot not taken" in m.text for m in app.messages) and app.screenshots.deferred is None
    assert not os.path.exists(tmp_path / "shot.png")
    assert app.loader.placeholder_text() == ("scene.toml did not load", error.text)
    shown = [text for *_, text in app.labels()]  # in the view, wrapped to its width
    assert shown[0] == "scene.toml did not load:" and "".join(shown[1:]).replace(" ", "") == error.text.replace(" ", "")
    # an unrelated error later (here a refused value) goes to the status bar; the view keeps the load's reason
    s.pump()
    before = s.screen()
    app.messages.say("screenshot size 0x0: each side must be 1 to 8192", "error")
    s.pump()
    assert app.loader.placeholder_text() == ("scene.toml did not load", error.text)
    assert [text for *_, text in app.labels()] == shown
    x, y, w, h = app.area.view_rect
    fh = app.area.framebuffer_size[1]
    np.testing.assert_array_equal(s.screen()[fh - y - h : fh - y, x : x + w], before[fh - y - h : fh - y, x : x + w])
    s.pump()
    image = app.view_image()
    assert not image[..., 3].any()  # still the placeholder
    assert not app.editor.save() and open(scene_file).read() == text
    # hot reload from the placeholder: the fixed file loads
    with open(scene_file, "w") as fh:
        fh.write(text.replace('"broken.ply"', '"builtin:sphere"'))
    s.run_loop(until=lambda: app.document.placeholder is None and app.loader.job is None, timeout=60)
    assert [o.mesh for o in app.scene.objects] == ["builtin:sphere"]
    s.pump()
    assert app.view_image()[..., 3].any() and not app.editor.unsaved
    assert app.ctx.error == "GL_NO_ERROR"


def test_revert_behind_a_placeholder_reads_the_file_again_in_the_background(viewer_session, tmp_path, monkeypatch):
    """The scene file is fine, its mesh was not: once the mesh is fixed, Revert loads it
    through the same background path (the reading thread waits for frames drawn meanwhile)."""
    mesh = tmp_path / "model.ply"
    mesh.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n")
    scene_file = write(tmp_path, "scene.toml", TORUS_TOML.replace("torus.ply", "model.ply"))
    s = viewer_session
    app, job = open_loading(s, scene_file)
    s.run_loop(until=lambda: app.loader.job is None, timeout=60)
    assert app.document.placeholder == scene_file and app.messages[-1].level == "error"
    positions, faces = torus_arrays(64, 32)
    write_binary_ply(str(mesh), positions, faces)
    gate = StageGate(monkeypatch, frames=2)
    assert app.editor.revert() and app.loader.job is not None and app.document.placeholder == scene_file

    def after_frame():
        gate.drawn(app.loader.job.stage if app.loader.job is not None else None)
        return app.document.placeholder is None

    s.run_loop(until=after_frame, timeout=60)
    assert gate.frames_in["reading"] >= 2 and gate.frames_in["normals"] >= 2, gate.frames_in
    assert app.scene.objects[0].geometry.face_count == 4096 and not app.editor.unsaved
    assert app.editor.revert() and app.scene.objects[0].geometry.face_count == 4096  # now the usual revert


def test_a_reading_wants_a_frame_only_now_and_then_an_upload_every_frame(viewer_session, monkeypatch):
    """Frames that only show a reading's progress are spaced (LOAD_PROGRESS_INTERVAL_S), so
    the reading thread keeps its core; the upload, a step a frame, and a finished read get
    every frame."""
    from types import SimpleNamespace

    from viewer.app.document import loading

    app = viewer_session.open(viewer.scene_from_dict({"objects": [{"mesh": "builtin:cube"}]}))
    reading = SimpleNamespace(staged=None, done=threading.Event())
    app.loader.job = reading
    monkeypatch.setattr(loading, "LOAD_PROGRESS_INTERVAL_S", 1e9)
    assert not app.loader.needs_frame()
    monkeypatch.setattr(loading, "LOAD_PROGRESS_INTERVAL_S", 0.0)
    assert app.loader.needs_frame()
    monkeypatch.setattr(loading, "LOAD_PROGRESS_INTERVAL_S", 1e9)
    reading.done.set()
    assert app.loader.needs_frame()  # its result is to be applied
    app.loader.job = SimpleNamespace(staged=("scene",), done=threading.Event())
    assert app.loader.needs_frame()  # uploading
    app.loader.job = None
    assert not app.loader.needs_frame()


def test_a_mesh_file_opens_in_a_scene_of_its_own(viewer_session, torus_file):
    s = viewer_session
    path = str(torus_file / "torus.ply")
    app, job = open_loading(s, path)
    assert app.scene.objects == [] and app._title == "Phong viewer: torus.ply"  # not "(none)"
    assert build_status(app).scene_name == "torus.ply"
    s.run_loop(until=lambda: app.loader.job is None and app.document.placeholder is None, timeout=120)
    expected = as_scene(path)  # what `render MESH` and viewer.show(MESH) frame
    assert app.scene.camera == expected.camera and app.scene.lights == expected.lights
    assert app.document.path is None and app.scene.objects[0].geometry.face_count == 262_144
    assert app.messages[-1].text == "mesh torus.ply: 262144 faces" and app._title == "Phong viewer: torus.ply"


def test_python_m_viewer_view_takes_a_screenshot_of_the_loaded_scene(tmp_path, torus_file):
    """As an outside check does it: start the viewer on a scene file, press S as soon as the
    window is there, quit; the screenshot is the scene, not the placeholder."""
    scene_file = str(torus_file / "torus.toml")
    with viewer_process(["view", scene_file, "--size", "640x480"], tmp_path) as (env, process):
        xdotool(env, "mousemove", "--sync", "500", "200")
        xdotool(env, "key", "s")
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob("screenshot-*.npy")) and time.monotonic() < deadline:
            time.sleep(0.1)
        xdotool(env, "key", "ctrl+q")
        out, err = process.communicate(timeout=60)
    assert process.returncode == 0 and "Traceback" not in err, err
    shots = list(tmp_path.glob("screenshot-*.npy"))
    assert len(shots) == 1
    image = np.load(shots[0])
    assert image[..., 3].mean() > 0.05  # the torus covers the view's middle: the loaded scene


# -- start-up: the scene first, the panel next (docs/viewer.md, "Start-up") --------------------


def test_the_first_frame_shows_the_scene_where_it_stays_when_the_panel_comes(viewer_session):
    """From the command line the panel (importing imgui-bundle) comes after the first frame: that
    frame draws the scene alone, laid out where it stays, then the panel is drawn beside it with
    the view's pixels unchanged; the uber fallback is compiled after the first frame too."""
    from viewer.app.app import App
    from viewer.features import derive_features

    s = viewer_session
    s.close_app()
    scene = viewer.load_scene(os.path.join(os.path.dirname(__file__), "..", "assets", "scenes", "default.toml"))
    app = s.app = App(s.window, scene, panel_after_first_frame=True)
    s.window.attach(app)
    uber = derive_features(scene, uber=True)
    assert app.panel is None and app.renderer.programs.cached(uber) is None
    before = app.area.view_rect
    app.frame()
    first = s.screen()
    assert app.panel is not None and app.renderer.programs.cached(uber) is not None
    assert app.needs_frame()  # the panel is drawn next, without input
    assert app.area.view_rect == before and app.area.ui_visible
    app.frame()
    second = s.screen()
    x0, y0, w, h = app.area.view_rect  # framebuffer pixels from the bottom; the screen's row 0 is the top
    rows = slice(first.shape[0] - y0 - h, first.shape[0] - y0)
    view_first, view_second = first[rows, x0 : x0 + w], second[rows, x0 : x0 + w]
    assert (view_first.astype(int).sum(axis=2) > 90).mean() > 0.1  # the scene is in the first frame
    differ = (view_first != view_second).any(axis=2)
    for lx, ly, _colour, _text in app.labels():  # the light labels are imgui's: they come with the panel
        left, top = int(lx) - x0 - 4, int(ly) - rows.start - 12
        differ[max(0, top) : top + 24, max(0, left) : left + 48] = False
    assert not differ.any(), np.argwhere(differ)[:5]
    panel_first, panel_second = first[:, :x0].astype(int), second[:, :x0].astype(int)
    assert len(np.unique(panel_first.reshape(-1, 3), axis=0)) == 1  # the panel's place: background only
    assert len(np.unique(panel_second.reshape(-1, 3), axis=0)) > 20  # the panel's widgets and text
    assert app.ctx.error == "GL_NO_ERROR"


def test_the_startup_study_reports_render_and_view_with_the_steps(tmp_path):
    from viewer.bench.speed import startup

    assert startup.run(True, str(tmp_path), rounds=1) == 0
    text = (tmp_path / "startup" / "startup.md").read_text()
    for line in (
        "whole process:",
        ": scene on screen ",
        ", panel on screen ",
        "(1 of 1 rounds checked on screen)",
        "scene on screen / render: ",
        "| window: glfw, GL context |",
        "| first frame of the scene: compile, upload, draw, present, swap |",
        "| after the first frame: the uber fallback, the panel (imgui-bundle) |",
        "| EGL context |",
    ):
        assert line in text, line
    import json

    summary = json.loads((tmp_path / "startup" / "startup.json").read_text())["summary"]["now"]
    assert 0 < summary["scene on screen"] <= summary["panel on screen"] and summary["rounds shown"] == 1
    assert summary["ratio"] == summary["scene on screen"] / summary["render_s"]
