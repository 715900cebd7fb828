"""Scene-specialised shaders: the feature set, its defines, and the equivalence of variants."""

from __future__ import annotations

import itertools
import os
import random
import re
import shutil
import subprocess

import numpy as np
import pytest

import viewer
from viewer import reference, resources, scene_from_dict
from viewer.features import derive_features, drawable_features
from viewer.renderer.programs import program_sources

from conftest import scene_id, shipped_scenes
from frames import assert_frames_agree, frame_tolerance

GLSLANG = shutil.which("glslangValidator")
SPECULAR_CODE = ("phong_specular", "blinn_specular", "specular_power", "reflect_light", "half_vector", "pow(")
ATTENUATION_CODE = ("distance_attenuation",)


def test_features_of_shipped_scenes():
    f = derive_features(viewer.load_scene(os.path.join(os.path.dirname(shipped_scenes()[0]), "many_lights.toml")))
    assert (f.point_lights, f.directional_lights) == (16, 0)
    assert f.light_attenuation and f.attenuation_models == ("plausible",)
    assert not f.ambient  # L_a = 0 in that scene
    f = derive_features(viewer.load_scene(os.path.join(os.path.dirname(shipped_scenes()[0]), "diffuse_only.toml")))
    assert f.specular == "none" and not f.light_attenuation and not f.eye_attenuation
    f = derive_features(viewer.load_scene(os.path.join(os.path.dirname(shipped_scenes()[0]), "eye_attenuation.toml")))
    assert f.eye_attenuation and f.directional_lights == 1 and f.point_lights == 0


def test_disabled_lights_are_not_compiled():
    s = scene_from_dict(
        {
            "lights": [{"position": [1, 1, 1]}, {"position": [2, 2, 2], "enabled": False, "attenuation": "physical"}],
            "objects": [{"mesh": "builtin:cube"}],
        }
    )
    f = derive_features(s)
    assert f.point_lights == 1 and not f.light_attenuation


def test_overrides_and_uber():
    s = scene_from_dict({"objects": [{"mesh": "builtin:cube"}]})
    assert derive_features(s, specular="phong").defines()["SPECULAR_MODEL"] == "1"
    assert derive_features(s, shading="vertex").defines()["SHADING_GOURAUD"] == "1"
    assert derive_features(s, uber=True).defines()["UBER_SHADER"] == "1"


def preprocess(text: str, stage: str, tmp_path) -> str:
    path = tmp_path / f"shader.{stage}"
    path.write_text(text)
    r = subprocess.run([GLSLANG, "-E", str(path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def code_only(preprocessed: str) -> str:
    return "\n".join(line for line in preprocessed.splitlines() if not line.lstrip().startswith("#"))


def test_diffuse_only_source_has_no_specular_or_attenuation_code(tmp_path):
    assert GLSLANG, "glslangValidator missing: scripts/setup.sh --test installs glslang-tools"
    scene = viewer.load_scene(os.path.join(os.path.dirname(shipped_scenes()[0]), "diffuse_only.toml"))
    features = derive_features(scene)
    vert, frag = program_sources(features, "mesh", resources.shader_dir())
    for src, stage in ((vert, "vert"), (frag, "frag")):
        code = code_only(preprocess(src.text, stage, tmp_path))
        for word in SPECULAR_CODE + ATTENUATION_CODE:
            assert word not in code, f"{stage}: {word} in a diffuse-only shader"
        assert "lambert" in code or stage == "vert"
    # ...while the uber shader has all of it
    uvert, ufrag = program_sources(derive_features(scene, uber=True), "mesh", resources.shader_dir())
    code = code_only(preprocess(ufrag.text, "frag", tmp_path))
    for word in SPECULAR_CODE + ATTENUATION_CODE:
        assert word in code


def test_phong_scene_has_no_blinn_code(tmp_path):
    scene = viewer.load_scene(os.path.join(os.path.dirname(shipped_scenes()[0]), "phong.toml"))
    _, frag = program_sources(derive_features(scene), "mesh", resources.shader_dir())
    code = code_only(preprocess(frag.text, "frag", tmp_path))
    assert "phong_specular" in code and "blinn_specular" not in code and "half_vector" not in code


# -- generated feature combinations ----------------------------------------------------


def combination_scene(point, directional, models, eye, shiny, specular, shading, ambient):
    lights = [
        {
            "type": "point",
            "position": [2.0 * np.cos(i), 1.5, 2.0 + np.sin(i)],
            "color": [1.0, 0.8, 0.6],
            "attenuation": models[i % len(models)],
            "coefficients": [1.0, 0.2, 0.1],
        }
        for i in range(point)
    ]
    lights += [{"type": "directional", "direction": [-1.0, -1.0 + i, -1.0], "color": 0.5} for i in range(directional)]
    return scene_from_dict(
        {
            "render": {"size": [72, 56], "specular": specular, "shading": shading},
            "camera": {"eye": [0.0, 0.5, 3.0]},
            "ambient": {"color": 0.1 if ambient else 0.0},
            "eye_attenuation": {"model": "plausible" if eye else "none", "coefficients": [0.5, 0.1, 0.05]},
            "lights": lights,
            "objects": [
                {
                    "mesh": "builtin:sphere_coarse",
                    "translate": [-0.6, 0, 0],
                    "scale": 0.7,
                    "material": {"kd": [0.7, 0.5, 0.3], "ks": 0.6 if shiny else 0.0, "shininess": 24.0},
                },
                {
                    "mesh": "builtin:cube",
                    "translate": [0.8, 0, -0.5],
                    "rotate": [30, 40, 0],
                    "scale": 0.5,
                    "smooth": False,
                    "material": {"kd": 0.6, "ks": 0.3 if shiny else 0.0, "shininess": 8.0},
                },
            ],
        }
    )


def combinations(count=24, seed=4):
    space = list(
        itertools.product(
            [0, 1, 3],
            [0, 1, 2],
            [("none",), ("physical",), ("plausible",), ("none", "physical", "plausible")],
            [False, True],
            [False, True],
            ["phong", "blinn"],
            ["fragment", "vertex"],
            [False, True],
        )
    )
    space = [c for c in space if c[0] + c[1] > 0]
    return random.Random(seed).sample(space, count)


def _combo_id(c):
    point, directional, models, eye, shiny, specular, shading, ambient = c
    return (
        f"p{point}d{directional}-{'+'.join(models)}-{'eye' if eye else ''}{'shiny' if shiny else 'matte'}"
        f"-{specular}-{shading}{'-amb' if ambient else ''}"
    )


COMBOS = combinations()


@pytest.mark.parametrize("combo", COMBOS, ids=[_combo_id(c) for c in COMBOS])
def test_specialised_equals_uber_and_reference(headless, record_worst, combo):
    scene = combination_scene(*combo)
    features = derive_features(scene)
    special = headless.render(scene, features=features)
    uber = headless.render(scene, features=derive_features(scene, uber=True))
    # Same arithmetic except where the uber shader multiplies by a neutral factor (1/(1+0+0))
    # or adds a zero term, and the order the compiler schedules it: a few float32 ulps.
    np.testing.assert_allclose(special, uber, rtol=1e-6, atol=2e-6)
    record_worst("specialised vs uber, absolute", float(np.abs(special - uber).max()))
    ref, buffers = reference.render_buffers(scene, features=features)
    c = assert_frames_agree(special, ref, buffers, frame_tolerance(scene), min_interior=50)
    record_worst("specialised vs reference, / max(1, |ref|)", c.interior_max_error)


@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_shipped_scene_specialised_equals_uber(headless, path):
    scene = viewer.load_scene(path)
    size = tuple(s // 4 for s in scene.render.size)
    special = headless.render(scene, size=size)
    uber = headless.render(scene, size=size, features=derive_features(scene, uber=True))
    np.testing.assert_allclose(special, uber, rtol=1e-6, atol=2e-6)


def all_variant_sources():
    seen = {}
    for combo in COMBOS:
        f = derive_features(combination_scene(*combo))
        seen[tuple(f.defines().items())] = f
    for path in shipped_scenes():
        scene = viewer.load_scene(path)
        for shading in ("fragment", "vertex"):
            f = derive_features(scene, shading=shading)
            seen[tuple(f.defines().items())] = f
            for own in drawable_features(scene, f):  # the per-object variants (issue 30)
                seen[tuple(own.defines().items())] = own
    f = derive_features(viewer.load_scene(shipped_scenes()[0]), uber=True)
    seen[tuple(f.defines().items())] = f
    return list(seen.values())


def test_every_variant_compiles_under_glslang_and_mesa(gl_ctx, tmp_path):
    assert GLSLANG, "glslangValidator missing: scripts/setup.sh --test installs glslang-tools"
    variants = all_variant_sources()
    assert len(variants) >= 20
    files = []
    for i, features in enumerate(variants):
        vert, frag = program_sources(features, "mesh", resources.shader_dir())
        program = gl_ctx.program(vertex_shader=vert.text, fragment_shader=frag.text)  # Mesa
        program.release()
        for src, stage in ((vert, "vert"), (frag, "frag")):
            path = tmp_path / f"variant{i}.{stage}"
            path.write_text(src.text)
            files.append(str(path))
    # glslang: compile each stage and link the pair (-l), all in a few processes
    for i in range(len(variants)):
        r = subprocess.run(
            [GLSLANG, "-l", str(tmp_path / f"variant{i}.vert"), str(tmp_path / f"variant{i}.frag")],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert r.returncode == 0, f"variant {variants[i]}:\n{r.stdout}{r.stderr}"
        assert not re.search(r"\bERROR\b", r.stdout), r.stdout
