"""`python -m viewer bench --quick` (the accuracy study), and the approximations it measures:
half precision (PRECISION_HALF) and Schlick's power (SPECULAR_POW_SCHLICK) on both renderers.

The study's numbers are checked only for relations that must hold whatever the machine
(per-fragment beats Gouraud where Gouraud is known to fail, error falls with tessellation, ...);
times are recorded, never asserted.
"""

from __future__ import annotations

import math
import os
import struct
import subprocess
import sys

import numpy as np
import pytest

from viewer import reference, resources, scene_from_dict
from viewer.bench import results
from viewer.bench.accuracy import metrics, variants
from viewer.bench.accuracy.analytic import render_sphere
from viewer.features import Features, derive_features
from viewer.reference import lighting as L
from viewer.renderer.glsl import ShaderSource, compile_program
from viewer.renderer.programs import program_sources

from conftest import ROOT
from frames import compare, frame_tolerance

# -- the quick study, run once as a user would --------------------------------------------------


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run(
        [sys.executable, "-m", "viewer", "bench", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
        env=env,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r


@pytest.fixture(scope="module")
def rows(quick_run):
    return results.read_csv(str(quick_run[0] / "results.csv"))


def pick(rows, **match):
    found = [r for r in rows if all(r[k] == v for k, v in match.items())]
    assert found, f"no row with {match}"
    return found


def one(rows, **match):
    found = pick(rows, **match)
    assert len(found) == 1, f"{len(found)} rows with {match}"
    return found[0]


# Columns every successful row has; the others are not applicable to some variants.
ALWAYS = {
    "rms",
    "max_abs",
    "psnr_srgb",
    "share_off_srgb",
    "interior_rms",
    "highlight_rms",
    "highlight_max",
    "edge_rms",
    "edge_max",
    "object_pixels",
    "highlight_pixels",
    "edge_pixels",
    "frame_ms",
    "wall_ms",
    "frames",
    "rounds",
    "samples_effective",
}


def test_csv_is_well_formed(quick_run, rows):
    out, _ = quick_run
    with open(out / "results.csv") as fh:
        header = fh.readline().strip().split(",")
    assert header == results.COLUMN_NAMES
    assert len(rows) == len(variants.build_variants(variants.QUICK))
    assert len({r["variant"] for r in rows}) == len(rows), "variant names must be unique"
    assert {r["group"] for r in rows} == {
        "tessellation",
        "normalisation",
        "specular",
        "precision",
        "power",
        "sampling",
        "reference",
    }
    types = {name: kind for name, kind, _ in results.COLUMNS}
    for r in rows:
        for name, value in r.items():
            assert value is None or isinstance(value, types[name]), (r["variant"], name, value)
        if r["status"] == "ok":
            for name in ALWAYS | ({"gpu_ms"} if r["renderer"] == "gpu" else set()):
                assert r[name] is not None and math.isfinite(r[name]), (r["variant"], name, r[name])
            for name in ("rms", "max_abs", "interior_rms", "edge_rms", "frame_ms", "wall_ms"):
                assert r[name] > 0.0, (r["variant"], name)
            assert 0.0 <= r["share_off_srgb"] <= 1.0
            assert r["highlight_pixels"] > 0 and r["edge_pixels"] > 0
            if r["samples"] == 1 and r["supersample"] == 1 and r["renderer"] != "analytic":
                assert r["rms_vs_f64_same_mesh"] is not None and math.isfinite(r["rms_vs_f64_same_mesh"])
        else:  # only a sample count beyond GL_MAX_SAMPLES may be missing, and then with no numbers
            assert r["status"].startswith("unavailable:") and r["samples"] > 1, r
            assert all(r[name] is None for name in ALWAYS), r


def test_plots_and_summary_are_written(quick_run):
    out, result = quick_run
    for name in ("pareto.png", "tessellation.png", "shininess.png", "sampling.png"):
        with open(out / name, "rb") as fh:
            data = fh.read()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
        width, height = struct.unpack(">II", data[16:24])
        assert width >= 600 and height >= 400 and len(data) > 20_000, (name, width, height, len(data))
    summary = (out / "summary.md").read_text()
    assert "Pareto-optimal" in summary and "GL: " in summary  # the renderer is named
    assert summary.strip() in result.stdout  # printed as well as written
    assert f"accuracy [{'#' * 30}]" in result.stderr  # the progress bar reached its end


def test_per_fragment_beats_gouraud_at_coarse_tessellation_and_high_shininess(rows):
    s = max(variants.QUICK.shininess)
    coarse = f"icosphere{min(variants.QUICK.meshes)}"
    fragment = one(rows, group="tessellation", shading="fragment", mesh=coarse, shininess=s)
    gouraud = one(rows, group="tessellation", shading="vertex", mesh=coarse, shininess=s)
    # Gouraud misses a highlight that falls between vertices: measured about 2x here.
    assert fragment["highlight_rms"] < 0.75 * gouraud["highlight_rms"]
    assert fragment["rms"] < gouraud["rms"]


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
def test_error_falls_with_tessellation(rows, shading):
    for s in variants.QUICK.shininess:
        series = sorted(pick(rows, group="tessellation", shading=shading, shininess=s), key=lambda r: r["faces"])
        assert len(series) == len(variants.QUICK.meshes)
        for key in ("interior_rms", "rms"):
            values = [r[key] for r in series]
            assert all(b < a for a, b in zip(values, values[1:])), (shading, s, key, values)
        # The highlight: from coarse to fine as a whole (Gouraud can stall while a facet holds it).
        assert series[-1]["highlight_rms"] < 0.5 * series[0]["highlight_rms"], (shading, s)


def test_supersampling_and_msaa_lower_edge_error(rows):
    for s in {variants.QUICK.base_shininess, max(variants.QUICK.shininess)}:
        single = one(
            rows, group="tessellation", shading="fragment", mesh=f"icosphere{variants.QUICK.base_mesh}", shininess=s
        )
        msaa4 = one(rows, group="sampling", samples=4, shininess=s)
        assert msaa4["samples_effective"] == 4
        assert msaa4["edge_rms"] < 0.6 * single["edge_rms"]
        previous = single["edge_rms"]
        for k in variants.QUICK.supersample:
            ssaa = one(rows, group="sampling", supersample=k, shininess=s)
            assert ssaa["samples_effective"] == k * k
            assert ssaa["edge_rms"] < 0.6 * previous, (k, ssaa["edge_rms"], previous)
            previous = ssaa["edge_rms"]
        # MSAA shades once per pixel: it cannot fix the highlight, only the silhouette.
        assert msaa4["highlight_rms"] == pytest.approx(single["highlight_rms"], rel=0.1)


def test_float64_reference_is_more_exact_than_float32(rows):
    f32 = one(rows, variant="NumPy reference float32")
    f64 = one(rows, variant="NumPy reference float64")
    # Against the float64 reference of the same mesh: exactly 0 for float64 itself; float32's
    # rounding (~1e-7 relative) shows, but far below any shading approximation.
    assert f64["rms_vs_f64_same_mesh"] == 0.0
    assert 0.0 < f32["rms_vs_f64_same_mesh"] < 1e-5
    # Against the analytic sphere both carry the same tessellation error; float32 adds nothing visible.
    assert f32["rms"] == pytest.approx(f64["rms"], rel=1e-3)


def test_reference_based_truth_agrees_with_the_analytic_sphere(rows):
    # The float64 reference on a fine mesh, supersampled, is the other ground truth: it must be
    # closer to the analytic sphere than any one-sample GPU frame.
    k, ss = variants.QUICK.mesh_truth
    mesh_truth = one(rows, variant=f"NumPy reference float64 icosphere{k} {ss}x{ss}")
    single = [r for r in rows if r["renderer"] == "gpu" and r["status"] == "ok" and r["samples_effective"] == 1]
    assert mesh_truth["rms"] < min(r["rms"] for r in single)


def test_approximations_cost_accuracy(rows):
    s = max(variants.QUICK.shininess)
    exact = one(
        rows, group="tessellation", shading="fragment", mesh=f"icosphere{variants.QUICK.base_mesh}", shininess=s
    )
    half = one(rows, group="precision", shininess=s)
    schlick = one(rows, group="power", shininess=s)
    # Same mesh, so rms_vs_f64_same_mesh isolates the arithmetic: float32 ~1e-6, half ~1e-3.
    assert exact["rms_vs_f64_same_mesh"] < 1e-5
    assert half["rms_vs_f64_same_mesh"] > 1e2 * exact["rms_vs_f64_same_mesh"]
    assert schlick["rms_vs_f64_same_mesh"] > 1e3 * exact["rms_vs_f64_same_mesh"]


def test_unknown_study_is_a_one_line_error(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "viewer", "bench", "--study", "nope", "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        env=dict(os.environ, PYTHONPATH=ROOT),
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "--study nope" in r.stderr and "accuracy" in r.stderr
    assert not (tmp_path / "x").exists()


# -- metrics ----------------------------------------------------------------------------------


def test_pareto_front():
    costs = [1.0, 2.0, 2.0, 3.0, 4.0, float("nan")]
    errors = [5.0, 3.0, 4.0, 3.0, 1.0, 0.1]
    # (2, 4) is beaten by (2, 3); (3, 3) is no better than (2, 3); NaN cost is never optimal.
    assert metrics.pareto_front(costs, errors).tolist() == [0, 1, 4]


def test_effective_samples_from_coverage():
    alpha = np.array([0.0, 1.0, 0.25, 0.5, 0.75])
    assert metrics.effective_samples(alpha) == 4
    assert metrics.effective_samples(np.array([0.0, 0.5, 1.0])) == 2
    assert metrics.effective_samples(np.array([0.0, 1.0])) == 1
    assert metrics.effective_samples(np.array([1 / 9, 4 / 9])) == 9


# -- the analytic sphere ---------------------------------------------------------------------


def test_analytic_sphere_matches_the_reference_on_a_fine_mesh():
    scene = variants.study_scene(5, 64.0, 48)
    features = derive_features(scene)
    exact = render_sphere(scene, features, samples=1).image
    ref, buffers = reference.render_buffers(scene, features=features)
    silhouette = reference.silhouette_mask(buffers)
    # Same pixels covered off the silhouette (an inscribed mesh's outline is within 0.05 px here).
    assert ((exact[..., 3] > 0) == (ref[..., 3] > 0))[~silhouette].all()
    inside = (exact[..., 3] > 0) & (ref[..., 3] > 0) & ~silhouette
    assert inside.sum() > 800
    # icosphere5's interpolated normals are off by ~1e-3 rad: radiance within 2e-2 at s = 64.
    assert np.abs(exact[..., :3] - ref[..., :3])[inside].max() < 2e-2
    # Supersampled coverage: the sphere's projected area, within a pixel row's worth.
    big = render_sphere(scene, features, samples=8).image
    assert abs(big[..., 3].sum() - exact[..., 3].sum()) < 2 * 48


# -- half precision and Schlick's power: both renderers ----------------------------------------

HALF_HARNESS = """#version 330 core
#include "lighting.glsl"
uniform sampler2D values;
out vec4 rounded;
void main() {
    rounded = vec4(to_half(texelFetch(values, ivec2(gl_FragCoord.xy), 0).r), 0.0, 0.0, 0.0);
}
"""
QUAD_VERT = """#version 330 core
in vec2 in_vert;
void main() { gl_Position = vec4(in_vert, 0.0, 1.0); }
"""


def half_cases() -> np.ndarray:
    rng = np.random.default_rng(5)
    random = rng.uniform(1, 2, 3000) * 2.0 ** rng.integers(-30, 18, 3000) * rng.choice([-1, 1], 3000)
    one_ulp = 2.0**-10
    special = [
        0.0,
        1.0,
        1 + one_ulp / 2,
        1 + 1.5 * one_ulp,
        1 - one_ulp / 4,
        65504.0,
        65519.0,
        70000.0,
        -1e9,
        2.0**-14,
        2.0**-14 * (1 - 2.0**-12),
        2.0**-24,
        2.0**-25,
        1.5 * 2.0**-24,
        1e-8,
        0.999,
    ]
    return np.concatenate([special, random]).astype(np.float32)


def test_to_half_numpy_values():
    assert L.to_half(1 + 2.0**-11) == 1.0  # a tie goes to the even mantissa
    assert L.to_half(1 + 3 * 2.0**-11) == 1 + 2.0**-9
    assert L.to_half(70000.0) == 65504.0  # saturates instead of overflowing
    assert L.to_half(3e-8) == 2.0**-24 and L.to_half(1e-8) == 0.0  # half's subnormals
    assert L.to_half(np.float32(0.1)).dtype == np.float32


def test_to_half_glsl_matches_numpy_bit_for_bit(gl_ctx, headless, tmp_path):
    path = tmp_path / "half.frag"
    path.write_text(HALF_HARNESS)
    vert = tmp_path / "quad.vert"
    vert.write_text(QUAD_VERT)
    defines = {
        "UBER_SHADER": "1",
        "SPECULAR_MODEL": "2",
        "LIGHT_ATTENUATION": "1",
        "EYE_ATTENUATION": "1",
        "PRECISION_HALF": "1",
    }
    program = compile_program(
        gl_ctx, ShaderSource(str(vert), {}, []), ShaderSource(str(path), defines, [resources.shader_dir()])
    )
    cases = half_cases()
    width = 64
    height = -(-len(cases) // width)
    data = np.zeros(width * height, np.float32)
    data[: len(cases)] = cases
    texture = gl_ctx.texture((width, height), 1, data.tobytes(), dtype="f4")
    texture.filter = (gl_ctx.NEAREST, gl_ctx.NEAREST)
    target = gl_ctx.texture((width, height), 4, dtype="f4")
    fbo = gl_ctx.framebuffer([target])
    quad = gl_ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
    vao = gl_ctx.vertex_array(program, [(quad, "2f", "in_vert")])
    try:
        fbo.use()
        gl_ctx.viewport = (0, 0, width, height)
        gl_ctx.disable(gl_ctx.DEPTH_TEST)
        texture.use(0)
        program["values"].value = 0
        vao.render(gl_ctx.TRIANGLE_STRIP)
        gpu = np.frombuffer(target.read(), dtype=np.float32).reshape(-1, 4)[: len(cases), 0]
    finally:
        headless.target((1, 1))[0].use()  # never release the bound framebuffer
        for obj in (vao, quad, fbo, target, texture, program):
            obj.release()
    expected = L.to_half(cases)
    # Exact: both are IEEE binary16 rounding (ties to even) of the same float32 values.
    mismatch = np.flatnonzero(gpu.view(np.uint32) != expected.view(np.uint32))
    assert not len(mismatch), [(float(cases[i]), float(gpu[i]), float(expected[i])) for i in mismatch[:5]]


def test_schlick_power_numpy():
    c = np.linspace(0.0, 1.0, 101)
    for s in (1.0, 8.0, 512.0):
        with L.compiled_with(specular_pow_schlick=True):
            approx = L.specular_power(c, s)
        expected = np.where(c > 0, c / (s - s * c + c), 0.0)
        np.testing.assert_allclose(approx, expected, rtol=1e-15, atol=0)
        assert approx[-1] == 1.0 and approx[0] == 0.0
    with L.compiled_with(specular_pow_schlick=True):
        assert L.specular_power(0.5, 0.0) == 1.0  # the 0^0 guard still holds
        assert L.specular_power(1.0 + 1e-7, 1e6) == 1.0  # and the clamp of c to 1
    assert L.specular_power(0.5, 8.0) == 0.5**8  # the switch is off again


def small_scene():
    return scene_from_dict(
        {
            "render": {"size": [64, 56]},
            "camera": {"eye": [0.0, 0.0, 3.2]},
            "lights": [
                {"type": "point", "position": [2.5, 2.0, 3.0]},
                {"type": "directional", "direction": [1.0, -1.0, -1.0], "color": 0.3},
            ],
            "objects": [
                {"mesh": "builtin:icosphere3", "material": {"kd": [0.5, 0.2, 0.1], "ks": 0.45, "shininess": 64.0}}
            ],
        }
    )


@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("shading", ["fragment", "vertex"])
def test_half_precision_frames_gpu_vs_reference(headless, specular, shading):
    scene = small_scene()
    exact = derive_features(scene, specular=specular, shading=shading)
    features = exact.with_(precision="half")
    gpu = headless.render(scene, features=features)
    ref, buffers = reference.render_buffers(scene, features=features)
    c = compare(gpu, ref, buffers, frame_tolerance(scene))
    # Both round the same inputs to binary16; the float32-vs-float64 difference upstream can
    # tip a value across a rounding boundary (odds ~1e-4 per value), costing up to one half
    # step, 2^-11 relative, times shininess in pow: so a few pixels may differ by ~0.02 at most.
    error = (np.abs(gpu[..., :3] - ref[..., :3])).max(axis=-1)
    interior = (gpu[..., 3] > 0.5) & (ref[..., 3] > 0.5) & ~reference.silhouette_mask(buffers)
    assert c.coverage_mismatch_off_silhouette == 0
    assert (error[interior] > frame_tolerance(scene)).mean() <= 0.005
    assert error[interior].max() < 0.02
    # ... and the define does something: half precision is visibly off the float32 frame.
    assert np.abs(gpu - headless.render(scene, features=exact)).max() > 1e-3


@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("shading", ["fragment", "vertex"])
def test_schlick_frames_gpu_vs_reference(headless, specular, shading):
    scene = small_scene()
    exact = derive_features(scene, specular=specular, shading=shading)
    features = exact.with_(specular_power="schlick")
    gpu = headless.render(scene, features=features)
    ref, buffers = reference.render_buffers(scene, features=features)
    # Schlick's rational function is smooth and has no pow to amplify rounding: the float32
    # frame tolerance applies unchanged.
    c = compare(gpu, ref, buffers, frame_tolerance(scene))
    assert c.coverage_mismatch_off_silhouette == 0
    assert c.interior_max_error <= c.tolerance, c
    assert np.abs(gpu - headless.render(scene, features=exact)).max() > 1e-2


def preprocessed(features: Features, tmp_path, stage: int) -> str:
    """The fragment or vertex shader for ``features`` after the GLSL preprocessor (Khronos' glslang)."""
    sources = program_sources(features, "mesh", resources.shader_dir())
    path = tmp_path / ("mesh.vert", "mesh.frag")[stage]
    path.write_text(sources[stage].text)
    r = subprocess.run(["glslangValidator", "-E", str(path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    return "".join(r.stdout.split())  # glslang re-spaces tokens: compare without whitespace


@pytest.mark.parametrize("stage", [0, 1])
def test_approximations_are_compiled_out_by_default(tmp_path, stage):
    assert Features().defines()["PRECISION_HALF"] == "0"
    assert Features().defines()["SPECULAR_POW_SCHLICK"] == "0"
    default = preprocessed(Features(), tmp_path, stage)
    assert "to_half" not in default and "shininess-shininess" not in default and "pow(c,shininess)" in default
    half = preprocessed(Features(precision="half"), tmp_path, stage)
    assert "p=to_half(p)" in half and "c=to_half(c)" in half and "pow(c,shininess)" in half
    schlick = preprocessed(Features(specular_power="schlick"), tmp_path, stage)
    assert "to_half" not in schlick and "pow(c,shininess)" not in schlick
    assert "c/(shininess-shininess*c+c)" in schlick
