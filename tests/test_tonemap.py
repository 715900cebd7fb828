"""Exposure and tone mapping: the NumPy operators, their GLSL twin, and the PNGs written with them."""

from __future__ import annotations

import os
import re

import numpy as np
import pytest

from viewer import resources, tonemap
from viewer.errors import ViewerError
from viewer.renderer.glsl import ShaderSource, compile_program

OPERATORS = tuple(tonemap.TONEMAP_CODES)
# Radiance from black to far past white, with the cases a frame may hold (NaN is guarded
# upstream; the operators still map it to black, +inf to white).
RAMP = np.concatenate([[0.0, -1.0, np.nan, np.inf, -np.inf, 1e30, 0.0031308], np.geomspace(1e-4, 1e4, 249)])

HARNESS = """#version 330 core
#include "tonemap.glsl"
uniform sampler2D radiance;
uniform float exposure_stops;
uniform int operator;
out vec4 color;
void main() {
    vec3 mapped = tone_map(texelFetch(radiance, ivec2(gl_FragCoord.xy), 0).rgb, exposure_stops, operator);
    color = vec4(mapped, srgb_encode(mapped).r);
}
"""
VERTEX = """#version 330 core
void main() { gl_Position = vec4(vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)) * 2.0 - 1.0, 0.0, 1.0); }
"""


def test_clamp_is_the_former_png_encoding():
    c = np.clip(np.nan_to_num(RAMP, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    expected = np.round(np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055) * 255).astype(np.uint8)
    np.testing.assert_array_equal(tonemap.display_pixels(RAMP), expected)


def test_operator_values():
    assert tonemap.tone_map(1.0, 0.0, "reinhard") == 0.5
    assert tonemap.tone_map(3.0, 0.0, "reinhard") == 0.75
    assert tonemap.tone_map(0.0, 0.0, "aces") == 0.0
    assert tonemap.tone_map(1.0, 0.0, "aces") == pytest.approx(2.54 / 3.16, rel=1e-15)
    assert tonemap.tone_map(np.inf, 0.0, "aces") == 1.0 and tonemap.tone_map(np.inf, 0.0, "reinhard") == 1.0
    for op in OPERATORS:
        mapped = tonemap.tone_map(RAMP[7:], 0.0, op)
        assert np.all(np.diff(mapped) >= 0.0) and mapped.min() >= 0.0 and mapped.max() <= 1.0, op
        assert tonemap.tone_map(np.nan, 0.0, op) == 0.0 and tonemap.tone_map(-2.0, 0.0, op) == 0.0


def test_one_stop_doubles_the_radiance():
    for op in OPERATORS:
        np.testing.assert_array_equal(tonemap.tone_map(RAMP[7:], 1.0, op), tonemap.tone_map(RAMP[7:] * 2.0, 0.0, op))
        np.testing.assert_array_equal(tonemap.tone_map(RAMP[7:], -3.0, op), tonemap.tone_map(RAMP[7:] / 8.0, 0.0, op))


@pytest.mark.parametrize("stops", [float("nan"), float("inf"), 65.0, "2"])
def test_bad_exposure_is_one_line_naming_the_option(stops):
    with pytest.raises(ViewerError, match=r"^--exposure .*: must be a number of stops"):
        tonemap.check_exposure(stops)


def test_glsl_and_numpy_twins_name_the_same_operators_and_constants():
    with open(os.path.join(resources.shader_dir(), "tonemap.glsl")) as fh:
        glsl = fh.read()
    for name, code in tonemap.TONEMAP_CODES.items():
        assert re.search(rf"#define TONEMAP_{name.upper()} {code}\b", glsl), name
    value = re.search(r"const float TONEMAP_RADIANCE_MAX = ([0-9.e+]+);", glsl).group(1)
    assert float(value) == tonemap.TONEMAP_RADIANCE_MAX


@pytest.mark.parametrize("stops", [0.0, 1.5, -2.0])
@pytest.mark.parametrize("operator", OPERATORS)
def test_glsl_tone_map_agrees_with_numpy(gl_ctx, tmp_path, operator, stops):
    path = tmp_path / "harness.frag"
    path.write_text(HARNESS)
    program = compile_program(gl_ctx, _vertex(tmp_path), ShaderSource(str(path), {}, [resources.shader_dir()]))
    width = RAMP.size
    radiance = np.repeat(RAMP.astype("f4")[:, None], 4, axis=1)
    source = gl_ctx.texture((width, 1), 4, radiance.tobytes(), dtype="f4")
    target = gl_ctx.texture((width, 1), 4, dtype="f4")
    fbo = gl_ctx.framebuffer([target])
    vao = gl_ctx.vertex_array(program, [])
    try:
        fbo.use()
        gl_ctx.viewport = (0, 0, width, 1)
        source.use(0)
        program["radiance"].value = 0
        program["exposure_stops"].value = stops
        program["operator"].value = tonemap.TONEMAP_CODES[operator]
        vao.render(vertices=3)
        out = np.frombuffer(target.read(), dtype="f4").reshape(width, 4).astype(np.float64)
    finally:
        gl_ctx.detect_framebuffer(0).use()
        for obj in (vao, fbo, target, source, program):
            obj.release()
    expected = tonemap.tone_map(RAMP.astype("f4"), stops, operator)
    # float32: exp2 and the rational curves are good to a few units of 6e-8 relative; the
    # operators' outputs are at most 1.
    np.testing.assert_allclose(out[:, 0], expected, rtol=0, atol=1e-6)
    np.testing.assert_allclose(out[:, 3], tonemap.srgb_encode(expected), rtol=0, atol=2e-6)
    # 8-bit codes: equal wherever the float value is not within the error of a rounding boundary
    codes = tonemap.srgb_encode(expected) * 255.0
    clear = np.abs(codes - np.floor(codes) - 0.5) > 1e-3
    np.testing.assert_array_equal(np.round(out[clear, 3] * 255.0), np.round(codes[clear]))


def _vertex(tmp_path):
    path = tmp_path / "harness.vert"
    path.write_text(VERTEX)
    return ShaderSource(str(path), {}, [])


# -- the command line: PNGs tone-mapped, float outputs untouched -------------------------------


def test_render_exposure_and_tonemap_change_the_png_only(tmp_path):
    from PIL import Image
    from test_cli import DEFAULT, run

    plain = tmp_path / "plain.npy"
    assert (
        run("render", DEFAULT, "-o", str(tmp_path / "plain.png"), "--npy", str(plain), "--size", "64x48").returncode
        == 0
    )
    for op in OPERATORS:
        png, npy = tmp_path / f"{op}.png", tmp_path / f"{op}.npy"
        r = run(
            "render",
            DEFAULT,
            "-o",
            str(png),
            "--npy",
            str(npy),
            "--size",
            "64x48",
            "--exposure",
            "1.5",
            "--tonemap",
            op,
        )
        assert r.returncode == 0, r.stderr
        np.testing.assert_array_equal(np.load(npy), np.load(plain))  # linear, untouched
        pixels = np.asarray(Image.open(png))
        np.testing.assert_array_equal(pixels, tonemap.display_pixels(np.load(npy)[..., :3], 1.5, op))
    assert not np.array_equal(
        np.asarray(Image.open(tmp_path / "aces.png")), np.asarray(Image.open(tmp_path / "clamp.png"))
    )


def test_render_bad_exposure_writes_nothing(tmp_path):
    from test_cli import DEFAULT, run

    out = tmp_path / "x.png"
    r = run("render", DEFAULT, "-o", str(out), "--exposure", "inf")
    assert r.returncode == 2 and "--exposure inf" in r.stderr and r.stderr.count("\n") == 1
    assert not out.exists()


# -- the 8-bit tables: display_pixels of a big float32 image is display_pixels_exact, byte for byte

F32_SPECIALS = np.array(
    [
        0.0,
        -0.0,
        np.inf,
        -np.inf,
        np.nan,
        -np.nan,
        1e-45,
        -1e-45,
        1.1754944e-38,
        3.4028235e38,
        -3.4028235e38,
        1.0,
        0.0031308,
        0.5,
        2.0,
    ],
    dtype=np.float32,
)
F32_PAYLOAD_NANS = np.array(
    [0x7F800001, 0x7FBFFFFF, 0x7FC00000, 0x7FFFFFFF, 0xFF800001, 0xFFFFFFFF], dtype=np.uint32
).view(np.float32)


def _codes_at_every_change(stops, operator):
    """Every float32 within 2048 values of a change of code, found on a grid of every 1024th
    float32 from 2^-30 to 2^30 times 2^-stops (each level's threshold lies between two grid values
    where the code differs; the window covers the whole gap and 1024 values beyond each side)."""
    low, high = np.float32(2.0 ** (-30 - stops)), np.float32(2.0 ** (30 - stops))
    grid = np.arange(low.view(np.uint32), high.view(np.uint32), 1024, dtype=np.uint32)
    codes = tonemap.display_pixels_exact(grid.view(np.float32), stops, operator)
    changes = grid[1:][codes[1:] != codes[:-1]].astype(np.int64)
    window = (changes[:, None] + np.arange(-2048, 1024)[None, :]).ravel()
    return window.astype(np.uint32).view(np.float32), changes.size


@pytest.mark.parametrize("stops", [0.0, 1.5, -2.25, 0.1, 64.0, -64.0])
@pytest.mark.parametrize("operator", OPERATORS)
def test_display_tables_give_the_exact_codes(operator, stops):
    assert tonemap.display_levels(stops, operator) is not None  # no bucket holds two levels
    near, changes = _codes_at_every_change(stops, operator)
    assert changes >= 200  # most of the 255 levels start inside the grid's range
    random_bits = np.random.default_rng(7).integers(0, 2**32, 1 << 20, dtype=np.uint64).astype(np.uint32)
    image = np.concatenate(
        [
            near,
            random_bits.view(np.float32),
            F32_SPECIALS,
            F32_PAYLOAD_NANS,
            RAMP.astype(np.float32),
            np.geomspace(1e-6, 1e6, 100_000, dtype=np.float32),
        ]
    )
    assert image.size >= tonemap.LEVELS_MIN_VALUES  # display_pixels takes the tables
    with np.errstate(invalid="ignore"):  # the signalling NaNs, widened to float64
        expected = tonemap.display_pixels_exact(image, stops, operator)
    np.testing.assert_array_equal(tonemap.display_pixels(image, stops, operator), expected)


def test_display_tables_of_an_image_shape():
    rng = np.random.default_rng(3)
    image = (rng.random((300, 400, 4), dtype=np.float32) * 2.0)[..., :3]  # strided, as a frame's RGB
    np.testing.assert_array_equal(tonemap.display_pixels(image), tonemap.display_pixels_exact(image))
    assert tonemap.display_pixels(image).shape == (300, 400, 3)


def test_two_levels_in_one_bucket_fall_back_to_the_exact_codes():
    thresholds = np.array([0x3F000001, 0x3F000002] + [0x3F800000] * 253, dtype=np.uint32)
    assert not tonemap.DisplayLevels(thresholds).exact
