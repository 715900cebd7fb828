"""The viewer with a big mesh (a modest one counted as big): loading shows its stage, a
failed load keeps the scene, orbiting draws the simplified stand-in and says so, and the
exact mesh is back once the camera stops; screenshots always see the exact mesh."""

from __future__ import annotations

import numpy as np
import pytest

import viewer
from app_harness import session
from viewer import lod
from viewer.bench.bigmesh import torus_arrays
from viewer.mesh_readers import write_binary_ply
from viewer.app.status import build_status
from viewer.renderer import HeadlessRenderer, draw


def make_scene():
    return viewer.scene_from_dict({"camera": {"eye": [0.3, 0.4, 3.2]},
                                   "lights": [{"type": "point", "position": [2.0, 2.0, 3.0]}],
                                   "objects": [{"mesh": "builtin:sphere", "material": {"ks": 0.5}}]})


@pytest.fixture(scope="module")
def viewer_session():
    with session((320, 240)) as s:
        yield s


@pytest.fixture
def big(monkeypatch, tmp_path):
    """A 65k-face torus file, and the limits lowered so it counts as big."""
    monkeypatch.setattr(lod, "SIMPLIFY_ABOVE_FACES", 10_000)
    monkeypatch.setattr(lod, "STAND_IN_FACES", 2_000)
    monkeypatch.setattr(draw, "ANALYSE_ALWAYS_FACES", 10_000)
    positions, faces = torus_arrays(256, 128)
    path = str(tmp_path / "torus.ply")
    write_binary_ply(path, positions, faces)
    return path


def test_orbiting_a_big_mesh_draws_its_stand_in_and_the_exact_mesh_when_still(viewer_session, big, tmp_path):
    app = viewer_session.open(make_scene(), panel=True)
    app.on_drop([big])
    assert app.load_job is not None and app.load_job.stage in ("reading", "normals")
    viewer_session.pump()  # the status bar draws the progress bar meanwhile
    status = build_status(app)
    assert status.loading == big or app.load_job is None
    app.wait_for_load()
    assert [o.geometry.face_count for o in app.scene.objects] == [65_536]
    exact_mesh = app.scene.objects[0].geometry
    viewer_session.pump()
    assert app.drawn_simplified is None
    app.stand_ins.get(exact_mesh)
    app.stand_ins.wait(60)
    app.options.panel = False  # the drag starts in the view, not on the panel
    viewer_session.pump()
    # Orbit, holding the button: the frames drawn meanwhile are the stand-in's, labelled.
    app.on_cursor_pos(100, 120)
    viewer_session.pump()
    app.on_mouse_button(0, 1, 0)
    app.on_cursor_pos(140, 110)
    viewer_session.pump()
    assert app.drawn_simplified is not None and "65,536" in app.drawn_simplified
    assert app.drawn_simplified in build_status(app).figures  # the status bar's first line
    moving = app.view.target.read()
    with HeadlessRenderer(ctx=app.ctx) as headless:
        exact = headless.render(app.scene, size=app.view_size, camera=app.camera, features=app.features())
        assert not np.array_equal(moving, exact)  # it really drew something else
        # A screenshot while moving is the exact mesh.
        png, npy = app.screenshot(str(tmp_path / "shot"))
        np.testing.assert_array_equal(np.load(npy), exact)
        app.on_mouse_button(0, 0, 0)
        viewer_session.pump(2)
        assert app.drawn_simplified is None
        np.testing.assert_array_equal(app.view.target.read(), exact)
    assert app.scene.objects[0].geometry is exact_mesh
    # A failed load leaves the scene as it was.
    broken = tmp_path / "broken.ply"
    broken.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n")
    app.on_drop([str(broken)])
    app.wait_for_load()
    assert app.scene.objects[0].geometry is exact_mesh
    assert app.messages[-1].level == "error" and "broken.ply" in app.messages[-1].text
    assert app.ctx.error == "GL_NO_ERROR"
