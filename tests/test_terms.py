"""Term views: ambient, diffuse, specular and one light alone, on the GPU and in the reference.

L_e = F_eye (k_a L_a + sum_i F_att L_s,i k_d max(n.l_i, 0) + sum_i F_att L_s,i S_i), so the three
term images add up to the full one; each term is computed with the same operations as in the
full image, only associated differently, so they agree to a few float32 roundings.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import viewer
from viewer import reference, resources
from viewer.errors import ViewerError
from viewer.features import TERM_CODES, derive_features
from viewer.reference import lighting as L
from viewer.reference import silhouette_mask
from viewer.scene import Attenuation

from conftest import SCENES, scene_id, shipped_scenes
from frames import assert_frames_agree, frame_tolerance

SIZE = (96, 72)
TERMS = ("ambient", "diffuse", "specular")
FLOAT32_ROUNDING = 2.0**-24  # half the float32 spacing at 1
# Off silhouettes: each of the four images carries ~1 rounding of its own magnitude per
# operation that differs (re-associated sums over up to 8 lights, the products with F_att and
# F_eye); measured at most 8 on the shipped scenes, GPU and reference. Relative to max(1, sum of
# magnitudes), as frames.py judges HDR values.
IDENTITY_ROUNDINGS = 12
# On silhouette pixels under Gouraud shading the GL interpolates each image's vertex radiance
# separately across sliver triangles (grazing the view), whose plane-equation gradients are
# large: measured 31 roundings there on llvmpipe.
SILHOUETTE_ROUNDINGS = 64


def _with_eye_attenuation(scene, model):
    scene = scene.copy()
    scene.eye_attenuation = Attenuation(model, (0.5, 0.1, 0.05))
    return scene


def _renderers(headless):
    return {
        "gpu": lambda scene, f: headless.render(scene, size=SIZE, features=f),
        "reference": lambda scene, f: reference.render(scene, size=SIZE, features=f),
    }


def _identity_error(full, parts, silhouette):
    covered = full[..., 3] > 0.5
    total = sum(p[..., :3].astype(np.float64) for p in parts)
    magnitude = sum(np.abs(p[..., :3].astype(np.float64)) for p in parts)
    error = (np.abs(total - full[..., :3]) / (FLOAT32_ROUNDING * np.maximum(1.0, magnitude))).max(axis=-1)
    return np.where(covered & ~silhouette, error, 0.0).max(), np.where(covered & silhouette, error, 0.0).max()


@pytest.mark.parametrize("renderer", ["gpu", "reference"])
@pytest.mark.parametrize("eye", ["none", "plausible"])
@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_ambient_plus_diffuse_plus_specular_is_the_full_image(headless, path, eye, renderer):
    scene = _with_eye_attenuation(viewer.load_scene(path), eye)
    draw = _renderers(headless)[renderer]
    full = draw(scene, derive_features(scene))
    parts = [draw(scene, derive_features(scene, term=t)) for t in TERMS]
    for part in parts:  # the same pixels covered; background pixels show the background
        np.testing.assert_array_equal(part[..., 3], full[..., 3])
        np.testing.assert_array_equal(part[full[..., 3] == 0], full[full[..., 3] == 0])
    _, buffers = reference.render_buffers(scene, size=SIZE)
    interior, silhouette = _identity_error(full, parts, silhouette_mask(buffers))
    assert interior <= IDENTITY_ROUNDINGS, f"{interior:.1f} roundings off silhouettes"
    assert silhouette <= SILHOUETTE_ROUNDINGS, f"{silhouette:.1f} roundings on silhouettes"
    assert (full[..., 3] > 0).sum() > 100


@pytest.mark.parametrize("renderer", ["gpu", "reference"])
def test_the_lights_one_by_one_add_up_to_diffuse_plus_specular(headless, renderer):
    scene = viewer.load_scene(f"{SCENES}/many_lights.toml")
    draw = _renderers(headless)[renderer]
    full = draw(scene, derive_features(scene))
    lights = [draw(scene, derive_features(scene, term=f"light:{i + 1}")) for i in range(len(scene.lights))]
    assert len(lights) >= 4
    assert all(np.abs(a[..., :3] - lights[0][..., :3]).max() > 1e-3 for a in lights[1:]), "lights differ"
    parts = lights + [draw(scene, derive_features(scene, term="ambient"))]
    _, buffers = reference.render_buffers(scene, size=SIZE)
    interior, _ = _identity_error(full, parts, silhouette_mask(buffers))
    assert interior <= IDENTITY_ROUNDINGS


@pytest.mark.parametrize("term", ["ambient", "diffuse", "specular", "light:2"])
@pytest.mark.parametrize("name", ["coloured_lights", "gouraud", "eye_attenuation"])
def test_term_views_agree_between_gpu_and_reference(headless, name, term):
    scene = viewer.load_scene(f"{SCENES}/{name}.toml")
    if term == "light:2" and len(scene.lights) < 2:
        term = "light:1"
    features = derive_features(scene, term=term)
    gpu = headless.render(scene, size=SIZE, features=features)
    ref, buffers = reference.render_buffers(scene, size=SIZE, features=features)
    assert_frames_agree(gpu, ref, buffers, frame_tolerance(scene))
    assert np.abs(ref[..., :3]).max() > 1e-3 or term == "specular" and name == "gouraud"


def test_a_light_term_of_a_directional_light(headless):
    scene = viewer.scene_from_dict(
        {
            "lights": [
                {"type": "point", "position": [2.0, 2.0, 3.0]},
                {"type": "directional", "direction": [1.0, -1.0, -1.0], "color": [0.2, 0.4, 1.0]},
            ],
            "objects": [{"mesh": "builtin:sphere_coarse", "material": {"kd": [0.8, 0.4, 0.2], "ks": 0.5}}],
        }
    )
    features = derive_features(scene, term="light:2")
    assert (features.term_point_light, features.term_directional_light) == (-1, 0)
    gpu = headless.render(scene, size=SIZE, features=features)
    ref, buffers = reference.render_buffers(scene, size=SIZE, features=features)
    assert_frames_agree(gpu, ref, buffers, frame_tolerance(scene))
    covered = gpu[..., 3] > 0.5
    assert gpu[covered, 2].max() > 2.0 * gpu[covered, 0].max()  # the blue light alone


def test_no_term_define_unless_a_term_is_chosen(tiny_scene):
    assert not any(k.startswith("TERM") for k in derive_features(tiny_scene).defines())
    assert not any(k.startswith("TERM") for k in derive_features(tiny_scene, uber=True).defines())
    assert derive_features(tiny_scene, term="specular").defines()["TERM_VIEW"] == "3"


def test_term_codes_are_the_same_in_glsl_numpy_and_features():
    with open(f"{resources.shader_dir()}/lighting.glsl") as fh:
        glsl = dict(re.findall(r"#define TERM_(\w+) (\d+)", fh.read()))
    for name, code in TERM_CODES.items():
        assert int(glsl[name.upper()]) == code == getattr(L, f"TERM_{name.upper()}")


@pytest.mark.parametrize(
    "term,words",
    [
        ("glossy", "ambient|diffuse|specular|light:N"),
        ("light", "ambient|diffuse|specular|light:N"),
        ("light:0", "light:1 to light:1"),
        ("light:2", "the scene has 1 light"),
        ("light:x", "light:1 to light:1"),
    ],
)
def test_bad_terms_are_one_line_naming_the_option(tiny_scene, term, words):
    with pytest.raises(ViewerError, match=re.escape(words)) as info:
        derive_features(tiny_scene, term=term)
    assert str(info.value).startswith(f"--term {term}:") and "\n" not in str(info.value)


@pytest.mark.parametrize("term", ["ambient", "specular", "light:2"])
def test_the_uber_shader_draws_the_same_term_views(headless, term):
    scene = viewer.load_scene(f"{SCENES}/coloured_lights.toml")
    specialised = headless.render(scene, size=SIZE, features=derive_features(scene, term=term))
    uber = headless.render(scene, size=SIZE, features=derive_features(scene, term=term, uber=True))
    # same equations, other code around them: float32 rounding only (frames.py's tolerance)
    assert np.abs(uber - specialised).max() <= frame_tolerance(scene)
    assert np.abs(specialised[..., :3]).max() > 1e-3
