"""The notebook widget: docs/notebook.ipynb executed with nbclient (its cells assert on the image),
and the widget's pieces checked directly."""

from __future__ import annotations

import math
import os

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

import viewer
from viewer.notebook import Viewer, orbit, scene_of, zoom

from conftest import ROOT, SCENES


def test_the_example_notebook_runs(tmp_path):
    notebook = nbformat.read(os.path.join(ROOT, "docs", "notebook.ipynb"), as_version=4)
    env_display = os.environ.pop("DISPLAY", None)  # headless, as in CI
    try:
        NotebookClient(
            notebook, timeout=180, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
        ).execute()
    finally:
        if env_display is not None:
            os.environ["DISPLAY"] = env_display
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    shown = [o for o in outputs if o.output_type == "execute_result"]
    assert any("application/vnd.jupyter.widget-view+json" in o.data for o in shown)  # the widget itself
    assert any("of the pixels show the scene" in o.get("text", "") for o in outputs if o.output_type == "stream")


def test_the_widget_frame_is_the_render(gl_ctx, headless):
    v = Viewer(f"{SCENES}/default.toml", size=(64, 48))
    try:
        scene = viewer.load_scene(f"{SCENES}/default.toml")
        with gl_ctx:
            expected = headless.render(scene, size=(64, 48))
        np.testing.assert_array_equal(v.image(), expected)
        from viewer.tonemap import display_pixels

        np.testing.assert_array_equal(v.canvas.get_frame(), display_pixels(expected[..., :3]))  # what is sent
        v.handle_event({"type": "resize", "width": 80, "height": 60, "ratio": 1.0})
        assert v.image().shape == (60, 80, 4)
        v.ks.value = 0.0
        assert all(o.material.ks == (0.0, 0.0, 0.0) for o in v.scene.objects)
        v.specular.value = "phong"
        assert v.scene.render.specular == "phong"
    finally:
        v.close()


def test_orbit_and_zoom_keep_the_target():
    camera = viewer.load_scene(f"{SCENES}/default.toml").camera
    distance = math.dist(camera.eye, camera.target)
    moved = orbit(camera, 40.0, -25.0)
    assert moved.target == camera.target and moved.eye != camera.eye
    assert math.dist(moved.eye, moved.target) == pytest.approx(distance, rel=1e-12)
    for _ in range(100):  # never over the pole
        moved = orbit(moved, 0.0, 1000.0)
    up = np.asarray(camera.up) / np.linalg.norm(camera.up)
    cosine = np.dot(np.subtract(moved.eye, moved.target), up) / distance
    assert abs(cosine) < math.cos(0.049)
    assert (
        math.dist(zoom(camera, 100.0).eye, camera.target)
        > distance
        > math.dist(zoom(camera, -100.0).eye, camera.target)
    )


def test_the_widget_orbits_as_the_window_does():
    """One orbit (viewer/transforms.py): a drag down raises the eye in the widget as in the window."""
    from viewer.app.camera import ORBIT_RADIANS_PER_PIXEL, OrbitCamera
    from viewer.notebook import ORBIT_PER_PIXEL

    camera = viewer.load_scene(f"{SCENES}/default.toml").camera
    widget = orbit(camera, 30.0, 20.0)
    window = OrbitCamera(camera)
    k = ORBIT_PER_PIXEL / ORBIT_RADIANS_PER_PIXEL
    window.orbit(30.0 * k, 20.0 * k)
    np.testing.assert_allclose(widget.eye, window.camera.eye, rtol=0, atol=1e-12)
    up = np.asarray(camera.up) / np.linalg.norm(camera.up)
    assert np.dot(np.subtract(widget.eye, camera.eye), up) > 0.0


def test_a_bare_mesh_is_framed():
    vertices = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10]], float) + 100.0
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    scene = scene_of((vertices, faces))
    image = viewer.reference.render(scene, size=(48, 36))
    covered = image[..., 3] > 0.5
    assert 0.05 < covered.mean() < 0.95 and not covered[0].any() and not covered[-1].any()


def test_the_sliders_edit_a_mesh_files_own_materials():
    v = Viewer(os.path.join(ROOT, "assets", "meshes", "globe.glb"), size=(48, 36))
    try:
        assert any(m.kd_map is not None for _, _, m in v.scene.drawables())  # the file's texture is drawn
        before = v.image()
        v.shininess.value = 2.0
        v.ks.value = 0.9
        assert all(m.shininess == 2.0 and m.ks == (0.9, 0.9, 0.9) for _, _, m in v.scene.drawables())
        assert not np.array_equal(v.image(), before)
    finally:
        v.close()
