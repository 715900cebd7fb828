"""Materials from mesh files (OBJ + MTL, GLB, PLY vertex colours) and texture maps: what the
loaders read, what bad input gives, and GPU frames against the reference (tests/frames.py's
tolerance, with its texture term) in both shading modes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.features import derive_features
from viewer.io.materials import metallic_roughness_material
from viewer.io.textures import MAX_TEXTURE_SIDE, load_texture, srgb_to_linear
from viewer.reference.texture import sample_bilinear

from conftest import assert_finite
from frames import assert_frames_agree, frame_tolerance, texture_tolerance
from material_fixtures import coloured_ply, grid, obj_text, scene_dict, textured_glb, three_group_obj, write_image


def load(folder, mesh, **kw):
    return viewer.scene_from_dict(scene_dict(mesh, **kw), str(folder), str(folder / "scene.toml"))


def compare(headless, scene, **options):
    gpu = headless.render(scene, **options).copy()
    ref, buffers = reference.render_buffers(scene, **options)
    assert_finite(gpu)
    return assert_frames_agree(gpu, ref, buffers, frame_tolerance(scene))


# -- OBJ + MTL ------------------------------------------------------------------------------


def test_usemtl_groups_are_parts_with_their_mtl_values_as_written(tmp_path):
    scene = load(tmp_path, three_group_obj(str(tmp_path)))
    obj = scene.objects[0]
    assert [p.name for p in obj.parts] == ["checker", "red", "glossy"]
    checker, red, glossy = (p.material for p in obj.parts)
    assert red.kd == (0.64, 0.1, 0.1) and red.ka == (0.1, 0.1, 0.1) and red.shininess == 10.0
    assert glossy.ks == (0.9, 0.9, 0.9) and glossy.shininess == 200.0
    assert checker.ks == (0.5, 0.5, 0.5)  # "Ks 0.5": one value is grey
    assert sorted(checker.maps()) == ["kd", "ks", "shininess"] and not red.maps()
    assert obj.geometry.face_count == sum(p.geometry.face_count for p in obj.parts)
    f = derive_features(scene)
    assert f.maps == ("kd", "ks", "shininess") and f.defines()["KD_MAP"] == "1"


def test_colour_maps_are_srgb_decoded_and_shininess_maps_linear(tmp_path):
    path = write_image(str(tmp_path / "grey.png"), np.full((2, 2, 3), 0.5))
    colour = load_texture(path, True, "x.mtl")
    linear = load_texture(path, False, "x.mtl")
    encoded = np.round(0.5 * 255) / 255
    np.testing.assert_allclose(colour.texels[0, 0, :3], srgb_to_linear(encoded), rtol=1e-7)
    np.testing.assert_allclose(linear.texels[0, 0, :3], encoded, rtol=1e-7)
    assert srgb_to_linear(1.0) == pytest.approx(1.0) and srgb_to_linear(0.04045) == pytest.approx(0.04045 / 12.92)


def test_the_scene_material_table_overrides_single_fields(tmp_path):
    mesh = three_group_obj(str(tmp_path))
    scene = load(tmp_path, mesh, material={"kd": [0.2, 0.3, 0.4], "shininess": 5.0})
    drawn = [m for _, _, m in scene.drawables()]
    assert all(
        m.kd == (0.2, 0.3, 0.4) and m.shininess == 5.0 and m.kd_map is None and m.shininess_map is None for m in drawn
    )
    assert drawn[1].ks == (0.3, 0.3, 0.3) and drawn[0].ks_map is not None  # not overridden: the file's
    assert scene.objects[0].material_overrides == ("kd", "shininess")
    plain = load(tmp_path, mesh, materials="scene")  # the default: one material
    assert plain.objects[0].parts == [] and len(plain.drawables()) == 1
    with pytest.raises(viewer.SceneError, match=r"objects\[0\]\.materials: must be one of 'scene', 'file'"):
        load(tmp_path, mesh, materials="mesh")


def test_bad_mtl_input_warns_one_line_each_and_loads(tmp_path, capsys):
    (tmp_path / "bad.mtl").write_text(
        "newmtl a\nKd 0.5 x 1\nKs -1 0.5 0.5\nNs 1e9\nmap_Kd missing.png\nfrobnicate 3\nPr 0.5\n"
    )
    positions, uvs, faces = grid(2)
    (tmp_path / "bad.obj").write_text(
        obj_text([("a", positions, uvs, faces), ("nowhere", positions + 3, None, faces)], "bad.mtl")
    )
    scene = load(tmp_path, "bad.obj")
    a, nowhere = (p.material for p in scene.objects[0].parts)
    assert a.kd == viewer.Material().kd and a.ks == (0.0, 0.5, 0.5) and a.shininess == 1e7 and not a.maps()
    assert nowhere == viewer.Material()
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 6, lines
    assert all(line.startswith(f"warning: {tmp_path}/scene.toml: objects[0].mesh: {tmp_path}/bad.") for line in lines)
    text = "\n".join(lines)
    for needle in (
        "bad.mtl:2",
        "bad.mtl:3",
        "bad.mtl:4",
        "missing.png not found",
        "frobnicate (line 6)",
        "usemtl nowhere",
    ):
        assert needle in text


def test_missing_mtl_file_and_missing_uvs(tmp_path, capsys):
    positions, uvs, faces = grid(2)
    (tmp_path / "a.obj").write_text(obj_text([("x", positions, None, faces)], "gone.mtl"))
    scene = load(tmp_path, "a.obj")
    assert scene.objects[0].parts[0].material == viewer.Material()
    assert "gone.mtl not found" in capsys.readouterr().err
    write_image(str(tmp_path / "kd.png"), np.full((2, 2, 3), 0.5))
    (tmp_path / "b.mtl").write_text("newmtl x\nmap_Kd kd.png\n")
    (tmp_path / "b.obj").write_text(obj_text([("x", positions, None, faces)], "b.mtl"))
    scene = load(tmp_path, "b.obj")
    assert not scene.objects[0].parts[0].material.maps()
    err = capsys.readouterr().err
    assert "needs texture coordinates" in err and err.count("\n") == 1


@pytest.mark.parametrize("kind", ["corrupt", "huge", "empty"])
def test_unusable_images_are_dropped_with_a_warning(tmp_path, capsys, kind):
    path = tmp_path / "img.png"
    if kind == "corrupt":
        path.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 40)
    elif kind == "huge":
        write_image(str(path), np.zeros((1, MAX_TEXTURE_SIDE + 1)))
    else:
        path.write_bytes(b"")
    assert load_texture(str(path), True, "m.mtl") is None
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("warning: m.mtl: texture") and "img.png" in err


def test_nan_uvs_are_set_to_zero_with_a_warning(tmp_path, headless, capsys):
    three_group_obj(str(tmp_path))
    text = (tmp_path / "groups.obj").read_text().replace("vt 0.0 0.0", "vt nan nan", 1)
    (tmp_path / "nan.obj").write_text(text)
    scene = load(tmp_path, "nan.obj")
    assert "texture coordinates are NaN" in capsys.readouterr().err
    assert np.isfinite(scene.objects[0].parts[0].geometry.uvs).all()
    compare(headless, scene)


def test_obj_errors_name_the_file_and_line(tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(viewer.SceneError, match=r"bad\.obj: line 4: vertex index out of range"):
        load(tmp_path, "bad.obj")


# -- glTF -----------------------------------------------------------------------------------


def test_metallic_roughness_mapping():
    m = metallic_roughness_material([0.8, 0.4, 0.2], metallic=0.0, roughness=0.5)
    alpha = 0.25
    assert m.shininess == pytest.approx(2.0 / alpha**2 - 2.0)
    assert m.kd == pytest.approx((0.8, 0.4, 0.2)) and m.ks == pytest.approx((0.04 * (m.shininess + 8) / 8,) * 3)
    metal = metallic_roughness_material([0.8, 0.4, 0.2], metallic=1.0, roughness=1.0)
    assert metal.kd == (0.0, 0.0, 0.0) and metal.shininess == 0.0 and metal.ks == pytest.approx((0.8, 0.4, 0.2))
    assert metallic_roughness_material([1, 1, 1], 0.0, 0.0).shininess == 1e4


def test_glb_nodes_keep_their_transforms_and_materials(tmp_path):
    scene = load(tmp_path, textured_glb(str(tmp_path)))
    parts = {p.name: p for p in scene.objects[0].parts}
    assert set(parts) == {"painted", "metal"}
    assert "kd" in parts["painted"].material.maps() and parts["metal"].material.kd == (0.0, 0.0, 0.0)
    metal = parts["metal"].geometry.positions
    np.testing.assert_allclose(metal.min(axis=0), [-2.0, -2.0, -1.0], atol=1e-12)  # scaled, then moved
    np.testing.assert_allclose(metal.max(axis=0), [2.0, -1.0, -1.0], atol=1e-12)
    painted = parts["painted"].geometry.positions
    assert np.ptp(painted[:, 2]) == pytest.approx(2 * math.sin(math.radians(30)), abs=1e-9)  # rotated


def test_glb_without_materials_uses_the_default(tmp_path, capsys):
    scene = load(tmp_path, textured_glb(str(tmp_path), materials=False))
    assert all(p.material == viewer.Material() for p in scene.objects[0].parts)
    assert "has no materials" in capsys.readouterr().err


# -- GPU against the reference ------------------------------------------------------------


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
@pytest.mark.parametrize("view", ["magnified", "minified", "grazing"])
def test_obj_mtl_maps_gpu_agrees_with_reference(tmp_path, headless, shading, view):
    """Magnified: ~15 pixels a texel; minified: the 7x5 map repeated 40 times (several texels a
    pixel, aliased alike in both); grazing: seen at 80 degrees from the normal."""
    uv_scale = {"magnified": 1.0, "minified": 40.0, "grazing": 4.0}[view]
    eye = {"magnified": (0.3, 0.4, 3.0), "minified": (0.3, 0.4, 4.5), "grazing": (0.0, 4.0, 0.7)}[view]
    scene = load(
        tmp_path,
        three_group_obj(str(tmp_path), uv_scale, n=8 if shading == "fragment" else 24),
        eye=eye,
        shading=shading,
    )
    assert texture_tolerance(scene) > 0.0
    compare(headless, scene)


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
def test_glb_gpu_agrees_with_reference(tmp_path, headless, shading):
    scene = load(tmp_path, textured_glb(str(tmp_path)), eye=(0.5, -0.3, 5.0), shading=shading)
    compare(headless, scene)


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
def test_vertex_coloured_ply_gpu_agrees_with_reference(tmp_path, headless, shading):
    scene = load(tmp_path, coloured_ply(str(tmp_path)), eye=(0.0, 0.5, 3.5), shading=shading)
    material = scene.objects[0].parts[0].material
    assert material.vertex_colors and derive_features(scene).vertex_colors
    image = headless.render(scene)
    covered = image[..., 3] > 0
    assert np.ptp(image[covered][:, 0]) > 0.3  # colours vary over the sphere
    compare(headless, scene)


def test_texture_code_is_compiled_only_when_maps_are_used(tmp_path, headless):
    textured = load(tmp_path, three_group_obj(str(tmp_path)))
    plain = load(tmp_path, "groups.obj", materials="scene")
    _, frag = headless.renderer.programs.sources(derive_features(textured))
    assert "#define KD_MAP 1" in frag.text
    _, frag = headless.renderer.programs.sources(derive_features(plain))
    assert "#define KD_MAP 0" in frag.text and "#define VERTEX_COLOR 0" in frag.text


def test_bilinear_weights_texel_centres_and_wrap():
    texels = np.zeros((2, 4, 4))
    texels[..., 0] = np.arange(8).reshape(2, 4)  # row 0 (v = 0): 0 1 2 3; row 1: 4 5 6 7
    at = lambda u, v: sample_bilinear(texels, np.array([[u, v]]))[0, 0]
    assert at(0.125, 0.25) == 0.0  # a texel centre: that texel
    assert at(0.25, 0.25) == 0.5  # half way between two centres
    assert at(0.0, 0.25) == 1.5  # the left edge: texel 0 and (wrapped) texel 3
    assert at(1.125, -0.75) == at(0.125, 0.25)  # repeat
    assert at(0.125, 0.5) == 2.0  # between the rows


SAMPLER_FRAG = """#version 330 core
#include "texture.glsl"
uniform sampler2D uv_in;
uniform sampler2D texels;
out vec4 sampled;
void main() { sampled = sample_bilinear(texels, texelFetch(uv_in, ivec2(gl_FragCoord.xy), 0).xy); }
"""
SAMPLER_VERT = """#version 330 core
in vec2 in_vert;
void main() { gl_Position = vec4(in_vert, 0.0, 1.0); }
"""


@pytest.mark.parametrize("shape", [(5, 7), (1, 1), (4, 4), (16, 3)])
def test_glsl_sampling_equals_the_numpy_twin(gl_ctx, tmp_path, shape):
    """The GLSL filter and its twin on float32-exact inputs: texel centres, edges, wraps, large
    and negative uv. Both compute t = fract(uv) size - 0.5 and two lerps; in float32 the GPU's t is
    off by ~size * 2^-24 and each lerp rounds once, so 4 size 2^-23 covers it (texels are in [0, 1])."""
    from viewer import resources
    from viewer.renderer.glsl import ShaderSource, compile_program

    rng = np.random.default_rng(11)
    h, w = shape
    texels = rng.random((h, w, 4)).astype("f4")
    centres = (np.stack(np.meshgrid(np.arange(w), np.arange(h)), -1).reshape(-1, 2) + 0.5) / [w, h]
    uv = np.concatenate(
        [
            rng.uniform(-3, 3, (3000, 2)),
            centres,
            centres + 1.0,
            [[0, 0], [1, 1], [0.5, 0.0], [-1e-7, 0.3], [7.25, -2.5]],
        ]
    )
    uv = uv.astype("f4")
    paths = {}
    for name, text in (("s.frag", SAMPLER_FRAG), ("s.vert", SAMPLER_VERT)):
        paths[name] = str(tmp_path / name)
        (tmp_path / name).write_text(text)
    program = compile_program(
        gl_ctx, ShaderSource(paths["s.vert"], {}, []), ShaderSource(paths["s.frag"], {}, [resources.shader_dir()])
    )
    side = 64
    rows = -(-len(uv) // side)
    packed = np.zeros((rows * side, 4), "f4")
    packed[: len(uv), :2] = uv
    uv_tex = gl_ctx.texture((side, rows), 4, packed.tobytes(), dtype="f4")
    map_tex = gl_ctx.texture((w, h), 4, texels.tobytes(), dtype="f4")
    out = gl_ctx.texture((side, rows), 4, dtype="f4")
    fbo = gl_ctx.framebuffer([out])
    quad = gl_ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
    vao = gl_ctx.vertex_array(program, [(quad, "2f", "in_vert")])
    try:
        for unit, (name, tex) in enumerate((("uv_in", uv_tex), ("texels", map_tex))):
            tex.filter = (gl_ctx.NEAREST, gl_ctx.NEAREST)
            tex.use(unit)
            program[name].value = unit
        fbo.use()
        gl_ctx.viewport = (0, 0, side, rows)
        vao.render(gl_ctx.TRIANGLE_STRIP)
        gpu = np.frombuffer(out.read(), "f4").reshape(-1, 4)[: len(uv)]
    finally:
        for obj in (vao, quad, fbo, out, map_tex, uv_tex, program):
            obj.release()
        gl_ctx.detect_framebuffer().use()
    ref = sample_bilinear(texels.astype(np.float64), uv.astype(np.float64))
    tolerance = 4 * max(w, h) * 2.0**-23 * 8  # |uv| up to 7.25: fract() loses log2(8) bits
    assert np.abs(gpu - ref).max() <= tolerance


def test_command_line_renders_a_mesh_file_and_warns_once_for_a_missing_map(tmp_path):
    import subprocess
    import sys

    three_group_obj(str(tmp_path))
    (tmp_path / "kd.png").unlink()
    (tmp_path / "scene.toml").write_text('[[objects]]\nmesh = "groups.obj"\nmaterials = "file"\n')
    for source in ("groups.obj", "scene.toml"):
        out = tmp_path / f"{source}.png"
        run = subprocess.run(
            [sys.executable, "-m", "viewer", "render", source, "-o", str(out), "--size", "64x48"],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert run.returncode == 0 and out.exists(), run.stderr
        lines = run.stderr.strip().splitlines()
        assert len(lines) == 1 and "kd.png not found; the map is ignored" in lines[0], lines
    assert lines[0].startswith("warning: scene.toml: objects[0].mesh: ")
