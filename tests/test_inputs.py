"""What viewer.render / HeadlessRenderer.render / viewer.reference.render take besides a Scene:
scene and mesh paths, trimesh objects, arrays; a bare mesh's framing camera and lights."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import trimesh

import viewer
from viewer import notebook, reference
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.inputs import DEFAULT_LIGHT_RIG, as_scene, framing_camera
from viewer.mesh import meshes

from conftest import ROOT, SCENES, assert_finite
from frames import assert_frames_agree, frame_tolerance
from material_fixtures import coloured_ply, three_group_obj

SIZE = (96, 72)


def sphere():
    mesh = trimesh.creation.icosphere(3, radius=2.0)
    mesh.apply_translation([5.0, -1.0, 2.0])
    return mesh


def test_each_input_kind_gives_a_scene(tmp_path):
    obj = three_group_obj(str(tmp_path))
    mesh = sphere()
    inputs = {
        "scene path": os.path.join(SCENES, "default.toml"),
        "mesh path": obj,
        "trimesh": mesh,
        "trimesh.Scene": trimesh.Scene([mesh]),
        "arrays": (mesh.vertices, mesh.faces),
        "arrays + normals": (mesh.vertices, mesh.faces, mesh.vertex_normals),
        "arrays + colours": (mesh.vertices, mesh.faces, None, np.full((len(mesh.vertices), 3), 0.25)),
    }
    for name, x in inputs.items():
        scene = as_scene(x)
        assert isinstance(scene, viewer.Scene) and scene.objects[0].geometry is not None, name
    assert len(as_scene(obj).objects[0].parts) == 3
    coloured = as_scene(inputs["arrays + colours"]).drawables()[0][2]
    assert coloured.vertex_colors and coloured.kd == (1.0, 1.0, 1.0)
    bytes_coloured = as_scene((mesh.vertices, mesh.faces, None, np.full((len(mesh.vertices), 4), 255, np.uint8)))
    np.testing.assert_allclose(bytes_coloured.objects[0].geometry.colors, 1.0)


def test_bare_meshes_are_framed_and_lit():
    mesh = sphere()
    scene = as_scene(mesh, size=SIZE)
    assert scene.render.size == SIZE
    assert [(l.type, l.direction) for l in scene.lights] == [(l.type, l.direction) for l in DEFAULT_LIGHT_RIG]
    cam = scene.camera
    view = cam.view_matrix()
    projection = cam.projection_matrix(SIZE[0] / SIZE[1])
    p = np.hstack([mesh.vertices, np.ones((len(mesh.vertices), 1))]) @ (projection @ view).T
    ndc = p[:, :3] / p[:, 3:]
    assert (np.abs(ndc) < 1.0).all()  # every vertex in view, inside near/far
    assert np.abs(ndc[:, :2]).max() > 0.6  # and the mesh fills a good part of it
    image = viewer.render(mesh, size=SIZE)
    assert 0.1 < image[..., 3].mean() < 0.9


def test_render_takes_every_kind_and_agrees_with_the_reference(tmp_path, headless):
    mesh = sphere()
    for x in (
        mesh,
        trimesh.Scene([mesh]),
        (mesh.vertices, mesh.faces),
        coloured_ply(str(tmp_path)),
        three_group_obj(str(tmp_path)),
    ):
        scene = as_scene(x, SIZE)
        gpu = headless.render(x, size=SIZE).copy()
        assert_finite(gpu)
        np.testing.assert_array_equal(gpu, headless.render(scene, size=SIZE))
        ref, buffers = reference.render_buffers(x, size=SIZE)
        np.testing.assert_array_equal(ref, reference.render(x, size=SIZE))
        assert_frames_agree(gpu, ref, buffers, frame_tolerance(scene))


def test_one_shot_render_takes_arrays():
    """viewer.render with its own context (no GL fixture here: it makes its context current)."""
    mesh = sphere()
    gpu = viewer.render((mesh.vertices, mesh.faces), size=SIZE)
    ref, buffers = reference.render_buffers((mesh.vertices, mesh.faces), size=SIZE)
    assert_frames_agree(gpu, ref, buffers, frame_tolerance(as_scene((mesh.vertices, mesh.faces))))


def test_scenes_built_in_code_render_with_their_defaults(headless):
    scene = viewer.Scene([viewer.SceneObject("builtin:sphere", material=viewer.Material(kd=(0.2, 0.4, 0.8)))])
    image = headless.render(scene, size=SIZE)
    ref = reference.render(scene, size=SIZE)
    assert scene.objects[0].geometry.face_count == 5120
    assert image[SIZE[1] // 2, SIZE[0] // 2, 3] == 1.0
    assert np.abs(image - ref).max() < 1e-3


@pytest.mark.parametrize(
    "bad, message",
    [
        (42, "cannot show or render a int"),
        ((np.zeros((3, 3)), np.array([[0.0, 1.0, 2.0]])), "faces: must be integer vertex indices"),
        ((np.zeros((3, 3)), np.array([[0, 1, 5]])), "face index out of range"),
        ((np.zeros((3, 3)), np.array([[0, 1, 2]]), None, np.zeros((2, 3))), "colours: must be"),
        ("missing.obj", "mesh file not found"),
    ],
)
def test_bad_inputs_are_one_line_errors(bad, message):
    with pytest.raises(viewer.ViewerError) as info:
        as_scene(bad)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_framing_camera_of_a_point_cloud_like_mesh_is_valid():
    cam = framing_camera(np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]), 1.0)
    assert 0.0 < cam.near < cam.far and np.isfinite(cam.view_matrix()).all()


# -- framing from the mesh's bounds ---------------------------------------------------------


def _framing_by_definition(positions, aspect, fov_y=40.0):
    """framing_camera as it was written before Mesh.bounds: NumPy reductions, float64."""
    p = np.asarray(positions, np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    centre = (lo + hi) / 2.0
    reach = float(np.sqrt(((p - centre) ** 2).sum(axis=1).max()))
    radius = max(reach, 1e-6 * max(1.0, float(np.abs(centre).max())))
    half_y = math.radians(fov_y) / 2.0
    distance = 1.15 * radius / math.sin(min(half_y, math.atan(math.tan(half_y) * aspect)))
    w = np.array([0.35, 0.3, 1.0]) / np.linalg.norm([0.35, 0.3, 1.0])
    return tuple(centre + distance * w), tuple(centre), (distance - radius) * 0.5, (distance + radius) * 2.0


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_framing_camera_from_bounds_is_the_definitions(dtype, monkeypatch):
    from viewer import inputs

    positions, faces = torus_arrays(40, 20)
    positions = (positions * [3.0, 1.0, 0.5] + [10.0, -2.0, 7.0]).astype(dtype)
    mesh = meshes.build_mesh(positions, faces)
    monkeypatch.setattr(inputs, "REACH_STEP_ROWS", 77)  # steps that do not divide the vertex count
    for aspect in (0.5, 1.0, 16 / 9):
        camera = framing_camera(mesh, aspect)
        assert (camera.eye, camera.target, camera.near, camera.far) == _framing_by_definition(positions, aspect)
        assert framing_camera(positions, aspect) == camera


def test_the_notebook_makes_scenes_by_the_same_code(tmp_path):
    """viewer.notebook turns a mesh into a scene as render and show do (inputs.as_scene): the
    same rig, framing, materials (globe.glb keeps its texture) and a trimesh.Scene accepted."""
    mesh = sphere()
    glb = os.path.join(ROOT, "assets", "meshes", "globe.glb")
    for x in (three_group_obj(str(tmp_path)), glb, mesh, trimesh.Scene([mesh]), (mesh.vertices, mesh.faces)):
        scene = notebook.scene_of(x, size=SIZE)
        assert scene == as_scene(x, size=SIZE)
        assert scene.camera == as_scene(x, size=SIZE).camera and scene.lights == list(DEFAULT_LIGHT_RIG)
    globe = notebook.scene_of(glb)
    assert any(material.kd_map is not None for _, _, material in globe.drawables())
    given = viewer.load_scene(os.path.join(SCENES, "default.toml"))
    copied = notebook.scene_of(given)
    assert copied == given and copied is not given and copied.objects[0].material is not given.objects[0].material
