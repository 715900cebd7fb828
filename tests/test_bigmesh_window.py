"""The viewer with a big mesh: loading a 1M-face file keeps frames coming in each of its
stages (reading, normals, upload) with the progress bar on screen, the old scene drawn
until the new one is up; a failed load or upload keeps the scene; orbiting (a modest mesh
counted as big) draws the simplified stand-in and says so, and the exact mesh is back once
the camera stops; screenshots always see the exact mesh."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from PIL import Image

import viewer
from viewer.app.ui.status import build_status
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.io.ply import write_binary_ply
from viewer.renderer import HeadlessRenderer
from viewer.renderer.policy import HARDWARE, SOFTWARE

from app_harness import StageGate, session


def make_scene():
    return viewer.scene_from_dict(
        {
            "camera": {"eye": [0.3, 0.4, 3.2]},
            "lights": [{"type": "point", "position": [2.0, 2.0, 3.0]}],
            "objects": [{"mesh": "builtin:sphere", "material": {"ks": 0.5}}],
        }
    )


@pytest.fixture(scope="module")
def viewer_session():
    with session((640, 480)) as s:  # the status bar fits (it shows the load's progress)
        yield s


# The software policy with its limits lowered: a 65k-face torus counts as big.
BIG_POLICY = replace(SOFTWARE, stand_in_above_faces=10_000, stand_in_faces=2_000, analyse_always_faces=10_000)


@pytest.fixture
def big(tmp_path):
    """A 65k-face torus file (the policy's limits lowered so it counts as big: BIG_POLICY)."""
    positions, faces = torus_arrays(256, 128)
    path = str(tmp_path / "torus.ply")
    write_binary_ply(path, positions, faces)
    return path


def test_orbiting_a_big_mesh_draws_its_stand_in_and_the_exact_mesh_when_still(viewer_session, big, tmp_path):
    app = viewer_session.open(make_scene(), panel=True, policy=BIG_POLICY)
    app.input.on_drop([big])
    assert app.loader.job is not None and app.loader.job.stage in ("reading", "normals")
    viewer_session.pump()  # the status bar draws the progress bar meanwhile
    status = build_status(app)
    assert status.loading == big or app.loader.job is None
    app.loader.wait_for_load()
    assert [o.geometry.face_count for o in app.scene.objects] == [65_536]
    exact_mesh = app.scene.objects[0].geometry
    viewer_session.pump()
    assert app.view.drawn_simplified is None
    app.view.stand_ins.get(exact_mesh)
    app.view.stand_ins.wait(60)
    app.options.panel = False  # the drag starts in the view, not on the panel
    viewer_session.pump()
    # Orbit, holding the button: the frames drawn meanwhile are the stand-in's, labelled.
    app.input.on_cursor_pos(100, 120)
    viewer_session.pump()
    app.input.on_mouse_button(0, 1, 0)
    app.input.on_cursor_pos(140, 110)
    viewer_session.pump()
    assert app.view.drawn_simplified is not None and "65,536" in app.view.drawn_simplified
    assert app.view.drawn_simplified in build_status(app).figures  # the status bar's first line
    moving = app.view.target.read()
    with HeadlessRenderer(ctx=app.ctx) as headless:
        exact = headless.render(app.scene, size=app.area.view_size, camera=app.camera, features=app.features())
        assert not np.array_equal(moving, exact)  # it really drew something else
        # A screenshot while moving is the exact mesh.
        png, npy = app.screenshots.take(str(tmp_path / "shot"))
        np.testing.assert_array_equal(np.load(npy), exact)
        app.input.on_mouse_button(0, 0, 0)
        viewer_session.pump(2)
        assert app.view.drawn_simplified is None
        np.testing.assert_array_equal(app.view.target.read(), exact)
    assert app.scene.objects[0].geometry is exact_mesh
    # A failed load leaves the scene as it was.
    broken = tmp_path / "broken.ply"
    broken.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n")
    app.input.on_drop([str(broken)])
    app.loader.wait_for_load()
    assert app.scene.objects[0].geometry is exact_mesh
    assert app.messages[-1].level == "error" and "broken.ply" in app.messages[-1].text
    assert app.ctx.error == "GL_NO_ERROR"


@pytest.fixture(scope="module")
def million_faces(tmp_path_factory):
    """A scene file with a 1,048,576-face torus (25 MB on the GPU: a few upload steps)."""
    folder = tmp_path_factory.mktemp("million")
    positions, faces = torus_arrays(1024, 512)
    write_binary_ply(str(folder / "torus_1M.ply"), positions, faces)
    (folder / "torus_1M.toml").write_text(
        '[camera]\neye = [0.0, 1.6, 3.2]\n[[lights]]\ntype = "point"\n'
        'position = [2.0, 3.0, 3.0]\n[[objects]]\nmesh = "torus_1M.ply"\n'
    )
    return str(folder / "torus_1M.toml")


def test_loading_a_big_mesh_keeps_the_window_drawing_in_every_stage(
    viewer_session, million_faces, tmp_path, monkeypatch
):
    """The app's own loop (App.run) draws the frames; the reading thread waits at each of
    its stages until the window has drawn frames that show it, so a window blocked by the
    load would stop the load itself (and fail here, with no timing involved)."""
    gate = StageGate(monkeypatch, frames=3)
    frames_in = gate.frames_in
    s = viewer_session
    app = s.open(make_scene(), panel=True, policy=SOFTWARE)  # 8 MiB steps, analyses in the background
    old_scene = app.scene
    shots, scenes_during_upload, bars = [], set(), []

    def after_frame():
        status = app.panel.status
        stage = status.loading_stage if status.loading else None
        gate.drawn(stage)
        if stage == "upload":
            scenes_during_upload.add(id(app.scene))
            x0, y0, x1, y1 = (int(round(v)) for v in app.panel.rects["status.latest"])
            screen = s.screen()
            bars.append((status.loading_fraction, screen[y0:y1, x0:x1].copy()))
            if len(shots) < 2:
                shots.append(str(tmp_path / f"upload-{len(shots)}.png"))
                Image.fromarray(screen).save(shots[-1])
        return app.loader.job is None and frames_in["upload"] > 0

    app.loader.load(million_faces)
    s.run_loop(until=after_frame, timeout=180)
    assert frames_in["reading"] >= 3 and frames_in["normals"] >= 3, frames_in
    # 25 MB in 8 MiB steps: frames between them, each showing the bar at its share.
    assert frames_in["upload"] >= 2, frames_in
    fractions = [f for f, _ in bars]
    assert fractions == sorted(fractions) and 0.0 < fractions[0] < fractions[-1] < 1.0
    assert not np.array_equal(bars[0][1], bars[-1][1])  # the bar's fill moved on screen
    assert scenes_during_upload == {id(old_scene)}  # the old scene is drawn until the new is up
    assert app.scene.objects[0].geometry.face_count == 1_048_576
    # The analyses finish in the background; their upload goes up in steps, frames in between.
    pending = []
    s.run_loop(
        until=lambda: (
            pending.append(app.renderer.uploads_pending())
            or not (app.renderer._analyses or app.renderer.analyses_ready())
        ),
        timeout=180,
    )
    gpu = app.renderer.gpu_mesh(app.scene.objects[0].geometry)
    assert gpu.analysed and gpu.complete and sum(pending) >= 2
    s.pump()
    with HeadlessRenderer(ctx=app.ctx) as headless:
        exact = headless.render(app.scene, size=app.area.view_size, camera=app.camera, features=app.features())
    np.testing.assert_array_equal(app.view_image(), exact)
    assert app.ctx.error == "GL_NO_ERROR"


@pytest.mark.parametrize("budget_ms, slow", [(1e9, False), (1e-9, True)], ids=["within budget", "over budget"])
def test_under_the_hardware_policy_a_stand_in_waits_for_a_measured_slow_frame(
    viewer_session, big, tmp_path, budget_ms, slow
):
    """Hardware: exact frames while orbiting unless a measured exact frame of the view (its
    timer query) exceeded the frame budget; within it no stand-in is even made. The status
    bar names the renderer and the policy."""
    policy = replace(
        HARDWARE,
        stand_in_above_faces=10_000,
        stand_in_faces=2_000,
        analyse_always_faces=10_000,
        frame_budget_ms=budget_ms,
    )
    app = viewer_session.open(make_scene(), panel=True, policy=policy)
    app.input.on_drop([big])
    app.loader.wait_for_load()
    viewer_session.pump(3)  # exact frames of the torus, their GPU times read
    assert build_status(app).renderer == "llvmpipe | policy: hardware"  # the status bar's third line
    Image.fromarray(viewer_session.screen()).save(str(tmp_path / "status.png"))
    app.options.panel = False  # the drag starts in the view, not on the panel
    app.input.on_cursor_pos(100, 120)
    viewer_session.pump()
    app.input.on_mouse_button(0, 1, 0)
    for x in range(140, 200, 20):  # the stand-in is made in a child process meanwhile (over budget)
        app.input.on_cursor_pos(x, 110)
        viewer_session.pump()
        # the first moving frame decided from the exact frames' time
        assert app.view.stand_in_gate.last_ms is not None and app.view.stand_in_gate.on is slow
        if slow:
            app.view.stand_ins.wait(60)
    viewer_session.pump()
    assert (app.view.drawn_simplified is not None) is slow, app.view.drawn_simplified
    if not slow:
        assert not app.view.stand_ins._pending and not app.view.stand_ins._done, "no stand-in made"
    app.input.on_mouse_button(0, 0, 0)
    viewer_session.pump(2)
    assert app.view.drawn_simplified is None


def test_a_failed_upload_keeps_the_scene(viewer_session, big, monkeypatch):
    app = viewer_session.open(make_scene(), panel=True, policy=BIG_POLICY)
    sphere = app.scene.objects[0].geometry

    def refuse(*args, **kwargs):
        raise RuntimeError("out of memory")  # as a buffer that cannot be made (moderngl.Error)

    monkeypatch.setattr(app.renderer, "upload_step", refuse)
    app.input.on_drop([big])
    app.loader.wait_for_load()
    assert app.loader.job is None and app.scene.objects[0].geometry is sphere
    assert app.messages[-1].level == "error" and "cannot upload to the GPU: out of memory" in app.messages[-1].text
    monkeypatch.undo()
    viewer_session.pump(2)
    assert app.scene.objects[0].geometry is sphere and app.ctx.error == "GL_NO_ERROR"


def test_scene_bounds_are_remembered_for_the_same_meshes_and_transforms():
    """The light markers ask for the bounds every frame: a big mesh is not walked again."""
    from dataclasses import replace

    from viewer.app import camera

    scene = make_scene()
    first = camera.scene_bounds(scene)
    calls = []
    compute = camera._bounds
    camera._bounds = lambda s: calls.append(s) or compute(s)
    try:
        again = camera.scene_bounds(scene)
        assert calls == [] and np.array_equal(again[0], first[0]) and again[1] == first[1]
        again[0][:] = 99.0  # the caller's copy
        assert np.array_equal(camera.scene_bounds(scene)[0], first[0])
        moved = scene.copy()
        moved.objects[0] = replace(moved.objects[0], translate=(1.0, 0.0, 0.0))
        center, radius = camera.scene_bounds(moved)
        assert len(calls) == 1 and np.allclose(center, first[0] + (1.0, 0.0, 0.0)) and radius == pytest.approx(first[1])
        other = viewer.scene_from_dict({"objects": [{"mesh": "builtin:cube"}]})
        camera.scene_bounds(other)
        assert len(calls) == 2  # another mesh: computed
    finally:
        camera._bounds = compute
