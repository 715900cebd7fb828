"""The Python API of issue 27: scenes built in code (viewer.Scene, add_mesh, add_light, Camera,
frame) checked by the scene file's rules and equal to their TOML twins bit for bit;
viewer.render's public options; viewer.to_srgb8 against the PNG `render` writes."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
import trimesh
from PIL import Image

import viewer
from viewer import SceneError, ViewerError
from viewer.io.scene_save import scene_document

SIZE = (96, 72)

TWIN_TOML = """
[render]
size = [96, 72]

[camera]
eye = [0.0, 0.5, 4.5]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_y = 40.0

[[lights]]
type = "point"
position = [3, 2, 3]
color = 1.0
attenuation = "physical"

[[lights]]
type = "directional"
direction = [1, -1, -0.5]
color = [0.2, 0.3, 0.5]

[[objects]]
mesh = "builtin:torus"
translate = [-0.6, 0, 0]
scale = 1.5
[objects.material]
kd = [0.8, 0.3, 0.2]
ks = 0.5
shininess = 48.0

[[objects]]
mesh = "builtin:cube"
translate = [1.0, 0.0, 0.0]
rotate = [10, 20, 30]
scale = [0.5, 0.7, 0.4]
smooth = false
[objects.material]
kd = 0.6
ka = [0.2, 0.1, 0.1]
"""


def code_twin() -> viewer.Scene:
    """TWIN_TOML built in code."""
    scene = viewer.Scene()
    scene.render.size = (96, 72)
    scene.add_mesh("builtin:torus", kd=[0.8, 0.3, 0.2], ks=0.5, shininess=48.0, translate=[-0.6, 0, 0], scale=1.5)
    scene.add_mesh(
        "builtin:cube",
        translate=np.array([1.0, 0.0, 0.0]),
        rotate=[10, 20, 30],
        scale=[0.5, 0.7, 0.4],
        smooth=False,
        material={"kd": 0.6, "ka": [0.2, 0.1, 0.1]},
    )
    scene.add_light("point", position=[3, 2, 3], color=1.0, attenuation="physical")
    scene.add_light("directional", direction=[1, -1, -0.5], color=[0.2, 0.3, 0.5])
    scene.camera = viewer.Camera(eye=[0, 0.5, 4.5], target=[0, 0, 0], up=[0, 1, 0], fov_y=40.0)
    return scene


def test_a_scene_built_in_code_equals_its_toml_twin_and_renders_bit_for_bit(tmp_path, headless):
    path = tmp_path / "twin.toml"
    path.write_text(TWIN_TOML)
    from_file, in_code = viewer.load_scene(path), code_twin()
    assert in_code == from_file
    gpu_file, gpu_code = headless.render(from_file), headless.render(in_code)
    assert gpu_file[..., 3].mean() > 0.05  # something is drawn
    assert np.array_equal(gpu_code, gpu_file)  # bit for bit
    assert np.array_equal(viewer.reference.render(in_code), viewer.reference.render(from_file))
    saved = viewer.save_scene(in_code, tmp_path / "saved.toml")  # written in full, loads back equal
    again = viewer.load_scene(saved)
    assert again == in_code
    assert np.array_equal(headless.render(again), gpu_code)


def test_an_empty_scene_has_an_empty_files_defaults():
    scene = viewer.Scene()
    scene.add_mesh("builtin:cube")
    assert scene == viewer.scene_from_dict({"objects": [{"mesh": "builtin:cube"}]})
    assert len(scene.lights) == 1  # the default light, as a file without [[lights]] has
    light = scene.add_light("directional", direction=[0, -1, 0])
    assert scene.lights == [light]  # gone once a light is added, as in a file
    with pytest.raises(SceneError, match="objects: is required"):
        viewer.render(viewer.Scene(), size=(8, 8))


def test_what_add_returns_is_edited_in_place_and_drawn(headless):
    scene = code_twin()
    before = headless.render(scene)
    obj = scene.objects[0]
    obj.material.kd = [0.2, 0.4, 0.9]
    scene.lights[0].position = np.array([2.0, 3.0, 1.0])
    after = headless.render(scene)
    twin = viewer.scene_from_dict(scene_document(scene))  # the same values as a file holds them
    assert not np.array_equal(before, after)
    assert twin == scene and np.array_equal(after, headless.render(twin))
    assert obj.material.kd == (0.2, 0.4, 0.9) and scene.lights[0].position == (2.0, 3.0, 1.0)


def test_numbers_are_normalised_as_in_toml():
    assert viewer.SceneObject("builtin:cube", scale=2.0).scale == (2.0, 2.0, 2.0)
    assert viewer.Material(kd=0.5).kd == (0.5, 0.5, 0.5)
    assert viewer.Light(color=np.float32(2.0)).color == (2.0, 2.0, 2.0)
    assert viewer.Light(attenuation="plausible").attenuation.coefficients == (1.0, 0.09, 0.032)


BAD_IN_CODE = [
    (lambda: viewer.SceneObject("builtin:cube", scale=0.0), "scale: must be non-zero"),
    (lambda: viewer.SceneObject("builtin:cube", scale="big"), "scale: must be a number or an array"),
    (lambda: viewer.SceneObject("builtin:cube", translate=[1, 2]), "translate: must be an array of 3 numbers"),
    (
        lambda: viewer.SceneObject(
            "",
        ),
        "mesh: must be a non-empty string",
    ),
    (lambda: viewer.Material(kd=[1, -1, 0]), "kd: element 1 must be >= 0"),
    (lambda: viewer.Material(shininess=float("nan")), "shininess: must be finite"),
    (lambda: viewer.Material(ks="shiny"), "ks: must be a number or an array"),
    (lambda: viewer.Light(position=[1, 2]), "position: must be an array of 3 numbers"),
    (lambda: viewer.Light("directional", direction=[0, 0, 0]), "direction: must not be the zero vector"),
    (lambda: viewer.Light(attenuation="quadratic"), "attenuation: must be one of"),
    (lambda: viewer.Light(type="spot"), "type: must be one of 'point', 'directional'"),
    (lambda: viewer.Camera(near=5.0, far=1.0), "camera.far: must be greater than near"),
    (lambda: viewer.Camera(fov_y=180), "camera.fov_y: must be <= 179"),
    (lambda: viewer.Camera(eye=[0, 0, 0]), "camera.target: must differ from eye"),
    (lambda: viewer.Scene().add_mesh("builtin:cube", shininess=-1), "objects[0].material.shininess: must be >= 0"),
    (lambda: viewer.Scene().add_mesh("builtin:cube", sheen=1), "objects[0].sheen: unknown field"),
    (lambda: viewer.Scene().add_mesh("builtin:nothing"), "objects[0].mesh"),
    (lambda: viewer.Scene().add_light("point", position="up"), "lights[0].position: must be an array"),
    (lambda: viewer.Scene().add_light("directional"), "lights[0].direction: is required"),
    (lambda: setattr(viewer.Scene(), "ambient", -1), "ambient: must be >= 0"),
    (lambda: setattr(viewer.Scene(), "camera", "front"), "camera: must be a viewer.Camera"),
]


@pytest.mark.parametrize("make,message", BAD_IN_CODE, ids=[m for _, m in BAD_IN_CODE])
def test_bad_values_made_in_code_raise_naming_the_field(make, message):
    with pytest.raises(SceneError) as caught:
        make()
    assert str(caught.value).startswith(message), str(caught.value)
    assert "\n" not in str(caught.value)


def test_add_mesh_refuses_with_the_loaders_own_words():
    table = {"mesh": "builtin:cube", "scale": [1, 0, 1], "material": {"kd": [2, "x", 0]}}
    with pytest.raises(SceneError) as from_file:
        viewer.scene_from_dict({"objects": [table]})
    with pytest.raises(SceneError) as in_code:
        viewer.Scene().add_mesh("builtin:cube", scale=[1, 0, 1], kd=[2, "x", 0])
    assert str(in_code.value) == str(from_file.value)


def test_a_refused_edit_keeps_the_last_good_value():
    camera = viewer.Camera(near=0.5, far=10.0)
    with pytest.raises(SceneError, match="^camera.far: must be greater than near"):
        camera.far = 0.25
    with pytest.raises(SceneError, match=r"^camera.near: must be less than far \(10\), got 20"):  # the field edited
        camera.near = 20.0
    assert (camera.near, camera.far) == (0.5, 10.0)
    material = viewer.Material(kd=0.3)
    with pytest.raises(SceneError, match="^kd:"):
        material.kd = [0.1, 0.2]
    assert material.kd == (0.3, 0.3, 0.3)
    attenuation = viewer.Light(attenuation="plausible").attenuation
    with pytest.raises(SceneError, match="^coefficients: F0, F1, F2 must not all be zero"):
        attenuation.coefficients = (0, 0, 0)
    assert attenuation.coefficients == (1.0, 0.09, 0.032)


def test_add_mesh_takes_arrays_and_trimesh_objects(headless):
    mesh = trimesh.creation.icosphere(2)
    scene = viewer.Scene()
    arrays = scene.add_mesh(
        (mesh.vertices, mesh.faces, None, np.full((len(mesh.vertices), 3), 0.5)), translate=[-1.2, 0, 0]
    )
    tri = scene.add_mesh(mesh, translate=[1.2, 0, 0], kd=[0.1, 0.9, 0.1])
    assert arrays.materials == "file" and arrays.material_overrides is None  # its vertex colours are drawn
    assert tri.material_overrides == ("kd",) and tri.drawables()[0][1].kd == (0.1, 0.9, 0.1)
    scene.frame()
    image = headless.render(scene, size=SIZE)
    ref = viewer.reference.render(scene, size=SIZE)
    assert image[..., 3].mean() > 0.05
    assert np.abs(image - ref).max() < 1e-3  # same frame (the suites check the tolerance proper)
    with pytest.raises(SceneError, match=r"^objects\[2\].scale"):
        scene.add_mesh(mesh, scale=0)


def test_frame_fits_every_object_in_view():
    scene = viewer.Scene()
    scene.add_mesh("builtin:sphere", translate=[5, 0, 0])
    scene.add_mesh("builtin:cube", translate=[-3, 2, 1], scale=2.0)
    camera = scene.frame()
    assert scene.camera is camera
    image = viewer.reference.render(scene, size=(80, 60))
    covered = image[..., 3] > 0
    assert covered.any()
    # nothing touches the border: every object is inside the view, with a margin
    assert not (covered[0].any() or covered[-1].any() or covered[:, 0].any() or covered[:, -1].any())
    direction = np.subtract(camera.eye, camera.target)
    assert np.allclose(direction / np.linalg.norm(direction), [0, 0, 1])  # the view direction kept


def test_render_has_the_command_lines_options_and_no_internals():
    scene = code_twin()
    with pytest.raises(TypeError):
        viewer.render(scene, program="flat")
    with pytest.raises(TypeError):
        viewer.render(scene, features=viewer.derive_features(scene))
    with pytest.raises(ViewerError, match="^specular: must be one of"):
        viewer.render(scene, specular="cook-torrance")
    full = viewer.render(scene, size=SIZE)
    parts = [viewer.render(scene, size=SIZE, term=t) for t in ("ambient", "diffuse", "specular")]
    np.testing.assert_allclose(sum(p[..., :3] for p in parts), full[..., :3], atol=2e-6)  # float32 sums of three
    reference = viewer.render(scene, size=SIZE, reference=True)
    assert np.array_equal(reference, viewer.reference.render(scene, size=SIZE))
    picture = viewer.render(scene, size=SIZE, exposure=1.0, tonemap="aces")
    assert picture.dtype == np.uint8 and np.array_equal(picture, viewer.to_srgb8(full, 1.0, "aces"))


def test_render_driver_picks_the_headless_opengl():
    code = (
        "import viewer, sys; sys.path.insert(0, 'tests'); from test_api import code_twin;"
        "from viewer.renderer import HeadlessRenderer;"
        "a = viewer.render(code_twin(), driver='softpipe');"
        "from viewer.context import create_headless_context, driver_name;"
        "print(driver_name(create_headless_context('softpipe')), a.shape, a[..., 3].mean() > 0.05)"
    )
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    result = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["softpipe", "(72,", "96,", "4)", "True"]
    bad = subprocess.run(
        [sys.executable, "-c", "import viewer; viewer.render('builtin:cube', driver='swrast')"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "driver: unknown OpenGL driver 'swrast'" in bad.stderr


@pytest.mark.parametrize("exposure,tonemap", [(0.0, "clamp"), (1.5, "reinhard"), (-1.0, "aces")])
def test_to_srgb8_is_the_png_render_writes(tmp_path, exposure, tonemap):
    path = tmp_path / "twin.toml"
    path.write_text(TWIN_TOML)
    png = tmp_path / "out.png"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "viewer",
            "render",
            str(path),
            "-o",
            str(png),
            "--exposure",
            str(exposure),
            "--tonemap",
            tonemap,
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    rgba = viewer.to_srgb8(viewer.render(path), exposure=exposure, tonemap=tonemap)
    assert rgba.dtype == np.uint8 and rgba.shape == (72, 96, 4)
    assert np.array_equal(rgba[..., :3], np.asarray(Image.open(png).convert("RGB")))
    coverage = viewer.render(path)[..., 3]
    assert np.array_equal(rgba[..., 3], np.round(coverage * 255).astype(np.uint8))
    assert set(np.unique(rgba[..., 3])) <= {0, 255}  # one sample per pixel: covered or not


def test_to_srgb8_refuses_what_is_not_an_image():
    with pytest.raises(ViewerError, match="expected an"):
        viewer.to_srgb8(np.zeros((4, 4)))
    with pytest.raises(ViewerError, match="^tonemap: must be one of"):
        viewer.to_srgb8(np.zeros((4, 4, 4)), tonemap="filmic")
    assert math.isclose(
        viewer.to_srgb8(np.full((1, 1, 3), 0.5))[0, 0, 0], round(255 * (1.055 * 0.5 ** (1 / 2.4) - 0.055))
    )


def test_an_object_made_directly_renders_as_the_file_says(headless):
    """SceneObject("builtin:cube", scale=2.0) (a TypeError at render time before the rules
    checked objects made in code) draws what `scale = 2.0` in a file draws."""
    in_code = viewer.Scene(
        [viewer.SceneObject("builtin:cube", scale=2.0, rotate=[30, 40, 0], material=viewer.Material(kd=0.4))]
    )
    from_file = viewer.scene_from_dict(
        {"objects": [{"mesh": "builtin:cube", "scale": 2.0, "rotate": [30, 40, 0], "material": {"kd": 0.4}}]}
    )
    assert in_code == from_file
    assert np.array_equal(headless.render(in_code, size=SIZE), headless.render(from_file, size=SIZE))
