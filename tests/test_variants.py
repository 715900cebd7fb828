"""Shader variants per object (issue 30): each part drawn with its own features gives the
image the scene's union program drew, bit for bit, in both renderers; both agree as before."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.bench.mixed_scenes import one_shiny_of, one_textured_of, plane_and_sphere
from viewer.errors import ShaderError, ViewerError
from viewer.features import (
    DEFAULT_SPECIALISE,
    FRAME_FIELDS,
    OBJECT_FIELDS,
    SPECIALISE_MODES,
    Features,
    ObjectPart,
    derive_features,
    drawable_features,
    object_features,
    specialise_features,
)
from viewer.renderer.programs import program_sources

from conftest import scene_id, shipped_scenes
from frames import assert_frames_agree, frame_tolerance

# Small frames: the suite's budget. Each is big enough for every object to cover many pixels.
MIXED = {
    "plane_and_sphere": lambda: plane_and_sphere((96, 72)),
    "one_shiny_of_4": lambda: one_shiny_of(4, (64, 64)),
    "one_textured_of_4": lambda: one_textured_of(4, (96, 96)),
}


@contextlib.contextmanager
def specialising(headless, mode, deferred=False):
    """Draw under ``mode``, forward (small frames of many triangles would shade deferred,
    whose programs are the frame's either way: test_deferred_shading_compiles_the_frame_s_features)."""
    before = headless.renderer.specialise
    headless.renderer.specialise = mode
    try:
        with headless.renderer.using(deferred=deferred):
            yield
    finally:
        headless.renderer.specialise = before


def both_modes(headless, scene, size=None):
    """(per-object frame, per-scene frame) of ``scene`` from the session's renderer."""
    frames = []
    for mode in ("object", "scene"):
        with specialising(headless, mode):
            frames.append(headless.render(scene, size=size).copy())
    return frames


def test_the_feature_split_covers_every_field_once():
    names = [f.name for f in dataclasses.fields(Features)]
    assert sorted(FRAME_FIELDS + OBJECT_FIELDS) == sorted(names) and not set(FRAME_FIELDS) & set(OBJECT_FIELDS)
    assert SPECIALISE_MODES == ("object", "scene") and DEFAULT_SPECIALISE == "object"
    assert viewer.renderer.Renderer.__init__.__defaults__[-1] == DEFAULT_SPECIALISE


def test_each_object_gets_its_own_effects_and_the_scene_keeps_the_union():
    scene = plane_and_sphere((32, 24))
    union = derive_features(scene)
    assert union.specular == "blinn" and union.point_lights == 2 and union.directional_lights == 1
    plane, sphere = drawable_features(scene)
    assert plane == union.with_(specular="none") and sphere == union
    assert object_features(scene, 0) == plane and object_features(scene, 1) == sphere
    assert plane.frame_part() == union.frame_part()  # lights, attenuation, shading: the frame's
    assert drawable_features(scene, specialise="scene") == [union, union]
    assert object_features(scene, 0, specialise="scene") == union
    uber = derive_features(scene, uber=True)
    assert drawable_features(scene, uber) == [uber, uber]  # one program for everything
    with pytest.raises(ViewerError, match="object 2: the scene has 2 objects"):
        object_features(scene, 2)
    with pytest.raises(ViewerError, match="expected object or scene"):
        drawable_features(scene, specialise="frame")


def test_maps_and_vertex_colours_are_the_object_s_own():
    scene = one_textured_of(3, (32, 32))
    union = derive_features(scene)
    assert union.maps == ("kd", "ks", "shininess")
    own = drawable_features(scene)
    textured = [f for f in own if f.maps]
    assert len(textured) == 1 and textured[0].maps == ("kd", "ks", "shininess")
    assert own[-1] == union.with_(maps=(), specular="none")  # a matte sphere: no maps, no lobe
    # Without the lobe a k_s or shininess map is never read: only the k_d map stays.
    part = ObjectPart(specular=False, ambient=True, maps=("kd", "ks", "shininess"))
    assert specialise_features(union, part).maps == ("kd",)
    assert specialise_features(union, ObjectPart(vertex_colors=True)).vertex_colors is False  # union has none
    assert union.object_part() == ObjectPart.union(ObjectPart.of(m) for _, _, m in scene.drawables())


def test_object_mode_draws_each_part_with_its_own_program(headless):
    scene = plane_and_sphere((48, 36))
    with specialising(headless, "object"):
        plan = headless.renderer.prepare(scene, (48, 36), flip_y=True)
        assert [f.specular for f in plan.features] == ["none", "blinn"]
        assert plan.programs[0] is not plan.programs[1]
        headless.render(scene)
        assert headless.renderer.variants.in_use() == drawable_features(scene)
    with specialising(headless, "scene"):
        plan = headless.renderer.prepare(scene, (48, 36), flip_y=True)
        assert plan.programs[0] is plan.programs[1] and plan.features == [derive_features(scene)] * 2
    with pytest.raises(ViewerError, match="expected object or scene"):
        headless.renderer.specialise = "objects"


@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_shipped_scenes_are_bit_equal_per_object_and_per_scene(headless, path):
    scene = viewer.load_scene(path)
    size = tuple(max(16, s // 8) for s in scene.render.size)
    per_object, per_scene = both_modes(headless, scene, size)
    np.testing.assert_array_equal(per_object, per_scene)
    ref_object = reference.render(scene, size=size, specialise="object")
    np.testing.assert_array_equal(ref_object, reference.render(scene, size=size, specialise="scene"))


@pytest.mark.parametrize("name", sorted(MIXED))
def test_mixed_scenes_bit_equal_and_agree_with_the_reference(headless, record_worst, name):
    scene = MIXED[name]()
    assert len(set(drawable_features(scene))) > 1  # the scene does mix variants
    per_object, per_scene = both_modes(headless, scene)
    assert (per_object[..., 3] > 0).mean() > 0.2
    np.testing.assert_array_equal(per_object, per_scene)
    ref, buffers = reference.render_buffers(scene, specialise="object")
    np.testing.assert_array_equal(ref, reference.render(scene, specialise="scene"))
    c = assert_frames_agree(per_object, ref, buffers, frame_tolerance(scene))
    record_worst("per-object GPU vs reference, / max(1, |ref|)", c.interior_max_error)


def test_term_and_vertex_shading_views_are_bit_equal_too(headless):
    scene = plane_and_sphere((48, 36))
    for features in (derive_features(scene, term="specular"), derive_features(scene, shading="vertex")):
        frames = []
        for mode in ("object", "scene"):
            with specialising(headless, mode):
                frames.append(headless.render(scene, features=features).copy())
        np.testing.assert_array_equal(*frames)


def test_deferred_shading_compiles_the_frame_s_features(headless):
    """The deferred pass lights every object at once: both its programs are the union's."""
    scene = one_shiny_of(4, (48, 48))
    features = derive_features(scene)
    draw, _ = headless.target((48, 48))
    frames = []
    for deferred in (False, True):
        with specialising(headless, "object", deferred):
            draw.use()
            draw.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            assert headless.renderer.deferrable(scene, features, (48, 48)) == deferred
            headless.renderer.draw(scene, (48, 48), features, flip_y=True, target=draw)
            frames.append(np.frombuffer(draw.read(components=4, dtype="f4"), "f4").copy())
            if deferred:
                assert headless.renderer.variants.in_use() == [features]  # the G-buffer pass: the union's
    np.testing.assert_allclose(frames[1], frames[0], rtol=0, atol=2e-6)  # test_render_paths: deferred vs forward


def test_a_variant_that_fails_to_compile_draws_with_the_frame_s_program(tmp_path, gl_ctx, capsys):
    """A --shader-dir edit that breaks only the diffuse variant: the union's program draws it (same
    pixels), and one warning line on stderr says so, once until the files are read again."""
    from viewer.renderer import HeadlessRenderer
    from viewer.resources import shader_dir

    text = open(f"{shader_dir()}/mesh.frag").read()
    head, _, rest = text.partition("\n")
    (tmp_path / "mesh.frag").write_text(f"{head}\n#if SPECULAR_MODEL == 0\n#error no lobe\n#endif\n{rest}")
    scene = plane_and_sphere((48, 36))
    with HeadlessRenderer(ctx=gl_ctx, shader_dir=str(tmp_path)) as mine, HeadlessRenderer(ctx=gl_ctx) as stock:
        with pytest.raises(ShaderError, match="no lobe"):
            mine.renderer.programs.get(drawable_features(scene)[0])
        image = mine.render(scene)
        assert mine.renderer.variants.in_use() == drawable_features(scene)
        np.testing.assert_array_equal(image, stock.render(scene))
        warned = capsys.readouterr().err.splitlines()
        assert warned == [
            "warning: the mesh variant 'ambient + diffuse, no lobe (k_s = 0)' does not compile, drawn with the"
            f" scene's program: {tmp_path / 'mesh.frag'}:3: preprocessor error: #error no lobe"
        ], warned
        assert [own for own, _ in mine.renderer.variants.fell_back] == [drawable_features(scene)[0]]
        generation = mine.renderer.programs.generation
        mine.render(scene)  # not compiled again until the files are read again, nor said again
        assert mine.renderer.programs.generation == generation
        assert capsys.readouterr().err == "" and len(mine.renderer.variants.fell_back) == 1


def test_shaders_command_prints_an_object_s_program_and_features(capsys):
    from viewer.cli import main
    from viewer.resources import asset_path

    path = asset_path("scenes", "diffuse_specular.toml")
    scene = viewer.load_scene(path)
    assert main(["shaders", path, "--object", "1"]) == 0  # 1-based (CONTRACT.md), the matte sphere
    frag = capsys.readouterr().out
    assert frag == program_sources(object_features(scene, 0))[1].text and "#define SPECULAR_MODEL 0" in frag
    assert main(["shaders", path, "--object", "4", "--features"]) == 0
    assert capsys.readouterr().out == object_features(scene, 3).describe() + "\n"
    assert "specular            phong" in object_features(scene, 3).describe()
    for wrong in ("0", "5"):
        assert main(["shaders", path, "--object", wrong]) == 2
        assert f"{path}: shaders --object {wrong}: the scene has 4 objects (1 to 4)" in capsys.readouterr().err
    # the deferred pass lights every object with the scene's union: an object's is not a thing to print
    assert main(["shaders", path, "--object", "1", "--program", "deferred"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: shaders --object 1 --program deferred:" in err and "union" in err and len(err.splitlines()) == 1


def test_render_command_and_api_take_the_switch(tmp_path):
    from viewer.cli import main

    scene = tmp_path / "mixed.toml"
    scene.write_text(MIXED_TOML)
    frames = {}
    for mode in SPECIALISE_MODES:
        npy = tmp_path / f"{mode}.npy"
        assert main(["render", str(scene), "-o", str(tmp_path / "x.png"), "--npy", str(npy), "--specialise", mode]) == 0
        frames[mode] = np.load(npy)
    np.testing.assert_array_equal(frames["object"], frames["scene"])
    np.testing.assert_array_equal(viewer.render(str(scene), specialise="scene"), frames["object"])
    with pytest.raises(ViewerError, match="specialise 'both'"):
        viewer.render(str(scene), specialise="both")


MIXED_TOML = """
[render]
size = [48, 32]
[[lights]]
type = "point"
position = [2.0, 3.0, 4.0]
[[objects]]
mesh = "builtin:sphere"
translate = [-0.8, 0.0, 0.0]
scale = 0.6
[objects.material]
ks = 0.0
[[objects]]
mesh = "builtin:sphere"
translate = [0.8, 0.0, 0.0]
scale = 0.6
"""
