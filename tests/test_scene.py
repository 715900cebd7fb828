"""Scene loading: defaults, colours, meshes, and every kind of bad input."""

from __future__ import annotations

import os

import numpy as np
import pytest

import viewer
from viewer import SceneError, scene_from_dict
from viewer.mesh.meshes import load_mesh

from conftest import shipped_scenes

MINIMAL = '[[objects]]\nmesh = "builtin:cube"\n'


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_minimal_scene_defaults(tmp_path):
    scene = viewer.load_scene(write(tmp_path, MINIMAL))
    assert scene.render.size == (640, 480)
    assert scene.render.specular == "blinn" and scene.render.shading == "fragment"
    assert scene.camera.eye == (0.0, 0.0, 4.0) and scene.camera.fov_y == 40.0
    assert scene.ambient == (0.05, 0.05, 0.05)
    assert scene.eye_attenuation.model == "none"
    assert len(scene.lights) == 1 and scene.lights[0].type == "point"
    assert scene.objects[0].geometry.face_count == 12


def test_contract_example_loads(tmp_path):
    text = """
[render]
size = [320, 240]
specular = "phong"
shading = "vertex"
background = [0.1, 0.2, 0.3]
[camera]
eye = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_y = 40.0
near = 0.1
far = 100.0
[ambient]
color = 0.05
[eye_attenuation]
model = "plausible"
coefficients = [1.0, 0.0, 0.01]
[[lights]]
type = "point"
position = [3.0, 3.0, 3.0]
color = [1.0, 1.0, 1.0]
attenuation = "plausible"
coefficients = [1.0, 0.09, 0.032]
[[lights]]
type = "directional"
direction = [-1, -1, -1]
color = 0.5
[[objects]]
mesh = "builtin:sphere"
translate = [0.0, 0.0, 0.0]
rotate = [0.0, 0.0, 0.0]
scale = [1.0, 2.0, 1.0]
smooth = true
[objects.material]
ka = 1.0
kd = [0.8, 0.3, 0.2]
ks = 0.5
shininess = 32.0
"""
    s = viewer.load_scene(write(tmp_path, text))
    assert s.render.size == (320, 240) and s.render.shading == "vertex"
    assert s.eye_attenuation.polynomial() == (1.0, 0.0, 0.01)
    assert s.lights[0].attenuation.polynomial() == (1.0, 0.09, 0.032)
    assert s.lights[1].type == "directional" and s.lights[1].color == (0.5, 0.5, 0.5)
    assert s.objects[0].material.kd == (0.8, 0.3, 0.2) and s.objects[0].material.ka == (1.0, 1.0, 1.0)
    assert s.objects[0].scale == (1.0, 2.0, 1.0)


@pytest.mark.parametrize("path", shipped_scenes(), ids=os.path.basename)
def test_shipped_scenes_load(path):
    scene = viewer.load_scene(path)
    assert scene.objects and all(o.geometry.face_count > 0 for o in scene.objects)


def test_attenuation_polynomials():
    from viewer.scene import Attenuation

    assert Attenuation("none", (5, 5, 5)).polynomial() == (1.0, 0.0, 0.0)
    assert Attenuation("physical", (5, 5, 5)).polynomial() == (0.0, 0.0, 1.0)
    assert Attenuation("plausible", (1, 2, 3)).polynomial() == (1, 2, 3)


def test_empty_lights_array_means_no_lights():
    s = scene_from_dict({"lights": [], "objects": [{"mesh": "builtin:cube"}]})
    assert s.lights == []


def test_mesh_path_relative_to_scene(tmp_path):
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = viewer.load_scene(write(tmp_path, '[[objects]]\nmesh = "m/tri.obj"\n'))
    assert scene.objects[0].geometry.face_count == 1


@pytest.mark.parametrize("fmt", ["obj", "ply", "stl", "off", "glb"])
def test_mesh_formats(tmp_path, fmt):
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=1)
    path = tmp_path / f"ball.{fmt}"
    mesh.export(str(path))
    loaded = load_mesh(str(path), str(tmp_path))
    assert loaded.face_count == 80
    # smooth normals of a sphere point outwards
    np.testing.assert_allclose(np.einsum("ij,ij->i", loaded.normals, loaded.positions), 1.0, atol=0.05)


def test_flat_and_smooth_normals():
    smooth = load_mesh("builtin:cube", ".", smooth=True)
    flat = load_mesh("builtin:cube", ".", smooth=False)
    assert flat.vertex_count == 36
    assert np.allclose(np.abs(flat.normals).max(axis=1), 1.0)  # axis-aligned face normals
    # averaged at corners: unit length, pointing outwards, not along any one face's axis
    assert np.allclose(np.linalg.norm(smooth.normals, axis=1), 1.0)
    assert (np.sign(smooth.normals) == np.sign(smooth.positions)).all()


def test_thin_sheet_normals_do_not_vanish():
    """Two faces back to back: their normals cancel; the vertex keeps a face's normal."""
    from viewer.mesh.meshes import build_mesh

    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    mesh = build_mesh(positions, np.array([[0, 1, 2], [0, 2, 1]]), smooth=True)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)
    assert mesh.stats["degenerate_normals"] == 3


# -- bad input: (scene text, expected field in the message, expected words) -----------

BAD_SCENES = [
    ("[[objects]\nmesh = 1", None, "TOML syntax error"),
    ("[render]\nsize = [640, 480]\n", "objects", "required"),
    ("objects = []\n", "objects", "non-empty"),
    ("[render]\nsize = [640]\n" + MINIMAL, "render.size", "width, height"),
    ("[render]\nsize = [0, 10]\n" + MINIMAL, "render.size", "between"),
    ('[render]\nspecular = "cook"\n' + MINIMAL, "render.specular", "one of"),
    ("[render]\nsamples = 3\n" + MINIMAL, "render.samples", "one of"),
    ("[render]\ncolour = 1\n" + MINIMAL, "render.colour", "unknown field"),
    ('[camera]\nfov_y = "wide"\n' + MINIMAL, "camera.fov_y", "must be a number"),
    ("[camera]\nfov_y = nan\n" + MINIMAL, "camera.fov_y", "finite"),
    ("[camera]\nnear = -1.0\n" + MINIMAL, "camera.near", "> 0"),
    ("[camera]\nnear = 5.0\nfar = 1.0\n" + MINIMAL, "camera.far", "greater than near"),
    ("[camera]\neye = [0, 0, 0]\n" + MINIMAL, "camera.target", "differ from eye"),
    ("[camera]\nup = [0, 0, 1]\n" + MINIMAL, "camera.up", "parallel"),
    ("[camera]\neye = [0, inf, 0]\n" + MINIMAL, "camera.eye", "finite"),
    ("[ambient]\ncolor = -0.5\n" + MINIMAL, "ambient.color", ">= 0"),
    ("[ambient]\ncolor = [1, 2]\n" + MINIMAL, "ambient.color", "3 numbers"),
    ("[ambient]\ncolor = true\n" + MINIMAL, "ambient.color", "number or an array"),
    (
        '[eye_attenuation]\nmodel = "plausible"\ncoefficients = [0, 0, 0]\n' + MINIMAL,
        "eye_attenuation.coefficients",
        "not all be zero",
    ),
    ('[[lights]]\ntype = "spot"\n' + MINIMAL, "lights[0].type", "one of"),
    ('[[lights]]\ntype = "directional"\n' + MINIMAL, "lights[0].direction", "required"),
    ('[[lights]]\ntype = "directional"\ndirection = [0, 0, 0]\n' + MINIMAL, "lights[0].direction", "zero vector"),
    ('[[lights]]\nposition = [1, 2, "x"]\n' + MINIMAL, "lights[0].position", "element 2"),
    ("[[lights]]\ncoefficients = [1, -0.1, 0]\n" + MINIMAL, "lights[0].coefficients", ">= 0"),
    ("[[lights]]\nintensity = -1\n" + MINIMAL, "lights[0].intensity", ">= 0"),
    (
        '[[lights]]\ntype = "directional"\ndirection = [0, -1, 0]\nposition = [1, 1, 1]\n' + MINIMAL,
        "lights[0].position",
        "unknown field",
    ),
    ("[[objects]]\nscale = 1\n", "objects[0].mesh", "required"),
    ('[[objects]]\nmesh = "builtin:teapot"\n', "objects[0].mesh", "unknown built-in"),
    ('[[objects]]\nmesh = "nothere.obj"\n', "objects[0].mesh", "not found"),
    ('[[objects]]\nmesh = "builtin:cube"\nscale = 0\n', "objects[0].scale", "non-zero"),
    (
        '[[objects]]\nmesh = "builtin:cube"\n[objects.material]\nshininess = -2\n',
        "objects[0].material.shininess",
        ">= 0",
    ),
    (
        '[[objects]]\nmesh = "builtin:cube"\n[objects.material]\nkd = [0.5, nan, 0.5]\n',
        "objects[0].material.kd",
        "finite",
    ),
    ('[[objects]]\nmesh = "builtin:cube"\nsmooth = 1\n', "objects[0].smooth", "true or false"),
    (
        '[[objects]]\nmesh = "builtin:cube"\n[objects.material]\nks = 0.5\ngloss = 3\n',
        "objects[0].material.gloss",
        "unknown field",
    ),
]


@pytest.mark.parametrize("text,field,words", BAD_SCENES, ids=[b[1] or "syntax" for b in BAD_SCENES])
def test_bad_scene_is_one_line_error_naming_file_and_field(tmp_path, text, field, words):
    path = write(tmp_path, text)
    with pytest.raises(SceneError) as info:
        viewer.load_scene(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(path)
    if field:
        assert f": {field}:" in message, message
    assert words in message, message


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        viewer.load_scene(str(tmp_path / "nothere.toml"))
    with pytest.raises(SceneError, match="directory"):
        viewer.load_scene(str(tmp_path))


def test_not_utf8(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_bytes(b"\xff\xfe[[objects]]")
    with pytest.raises(SceneError, match="UTF-8"):
        viewer.load_scene(str(path))


MESH_FILES = [
    ("empty.obj", "# nothing here\n", "no triangle faces"),
    ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangle faces"),
    ("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "non-finite"),
    ("garbage.ply", "this is not a ply file\n", "cannot read mesh"),
    ("garbage.stl", "solid x\n facet normal 0 0\n", "no triangle faces"),
    ("mesh.xyz", "1 2 3\n", "unsupported mesh format"),
]


@pytest.mark.parametrize("name,content,words", MESH_FILES, ids=[m[0] for m in MESH_FILES])
def test_bad_mesh_files(tmp_path, name, content, words):
    (tmp_path / name).write_text(content)
    path = write(tmp_path, f'[[objects]]\nmesh = "{name}"\n')
    with pytest.raises(SceneError) as info:
        viewer.load_scene(path)
    message = str(info.value)
    assert "\n" not in message and words in message, message
    assert "objects[0].mesh" in message and name in message


def test_scene_copy_shares_meshes_but_not_settings():
    s = scene_from_dict({"objects": [{"mesh": "builtin:cube"}]})
    c = s.copy()
    c.objects[0].material.ks = (0.0, 0.0, 0.0)
    assert s.objects[0].material.ks == (0.5, 0.5, 0.5)
    assert c.objects[0].geometry is s.objects[0].geometry
