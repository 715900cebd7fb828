"""The command line, run as a user would: a separate process, exit codes, files written."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from conftest import SCENES

DEFAULT = os.path.join(SCENES, "default.toml")


def run(*args, cwd=None):
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    return subprocess.run(
        [sys.executable, "-m", "viewer", *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=120
    )


def test_render_png_and_npy(tmp_path):
    png, npy = tmp_path / "out.png", tmp_path / "out.npy"
    r = run("render", DEFAULT, "-o", str(png), "--npy", str(npy), "--size", "96x64")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    img = np.load(npy)
    assert img.shape == (64, 96, 4) and img.dtype == np.float32
    pixels = np.asarray(Image.open(png))
    assert pixels.shape == (64, 96, 3)
    from viewer.tonemap import display_pixels

    np.testing.assert_array_equal(pixels, display_pixels(img[..., :3]))


def test_render_reference_has_the_same_conventions(tmp_path):
    gpu, ref = tmp_path / "gpu.npy", tmp_path / "ref.npy"
    for out, extra in ((gpu, []), (ref, ["--reference"])):
        r = run("render", DEFAULT, "-o", str(tmp_path / "x.png"), "--npy", str(out), "--size", "80x60", *extra)
        assert r.returncode == 0, r.stderr
    a, b = np.load(gpu), np.load(ref)
    assert a.shape == b.shape
    assert ((a[..., 3] > 0) != (b[..., 3] > 0)).mean() < 0.005
    both = (a[..., 3] > 0) & (b[..., 3] > 0)
    assert np.median(np.abs(a - b)[both]) < 1e-5


@pytest.mark.parametrize(
    "args,words",
    [
        (["render", "nothere.toml", "-o", "{tmp}/o.png"], "nothere.toml: scene file not found"),
        (["render", DEFAULT, "-o", "{tmp}/o.png", "--size", "big"], "--size must be WIDTHxHEIGHT"),
        (["render", DEFAULT, "-o", "{tmp}/o.png", "--specular", "cook"], "invalid choice"),
        (["render", DEFAULT, "-o", "{tmp}/o.png", "--shader-dir", "{tmp}/none"], "not a directory"),
        (["render", DEFAULT, "-o", "{tmp}/missing/dir/o.png"], "does not exist"),
        (["render", "{tmp}/bad.toml", "-o", "{tmp}/o.png"], "bad.toml: camera.fov_y: must be a number"),
        (["render", DEFAULT], "required: -o"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, args, words):
    (tmp_path / "bad.toml").write_text('[camera]\nfov_y = "wide"\n[[objects]]\nmesh = "builtin:cube"\n')
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    r = run(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert words in r.stderr, r.stderr
    assert not (tmp_path / "o.png").exists()


def test_existing_output_survives_a_failed_render(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    (tmp_path / "bad.toml").write_text('[[objects]]\nmesh = "builtin:nothing"\n')
    r = run("render", str(tmp_path / "bad.toml"), "-o", str(out))
    assert r.returncode == 2
    assert out.read_bytes() == b"precious"


def test_shaders_prints_the_compiled_fragment_shader():
    r = run("shaders", DEFAULT)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "#version 330 core"
    assert "#define NUM_POINT_LIGHTS 1" in lines and "#define NUM_DIRECTIONAL_LIGHTS 1" in lines
    assert "void main() {" in lines


def test_shaders_output_compiles_as_printed(gl_ctx):
    frag = run("shaders", DEFAULT).stdout
    vert = run("shaders", DEFAULT, "--stage", "vert").stdout
    program = gl_ctx.program(vertex_shader=vert, fragment_shader=frag)
    assert "Frame" in program and "Object" in program
    program.release()


@pytest.mark.parametrize("program", ["mesh", "flat", "gbuffer", "deferred"])
def test_shaders_prints_every_program_as_the_renderer_compiles_it(program):
    """--program names every program of the renderer's table, and prints the text its cache compiles."""
    from viewer import load_scene
    from viewer.features import derive_features
    from viewer.renderer.programs import PROGRAMS, program_sources

    assert sorted(PROGRAMS) == ["deferred", "flat", "gbuffer", "mesh"]
    features = derive_features(load_scene(DEFAULT))
    for stage, source in zip(("vert", "frag"), program_sources(features, program)):
        r = run("shaders", DEFAULT, "--program", program, "--stage", stage)
        assert r.returncode == 0, r.stderr
        assert r.stdout == source.text


def test_shaders_features():
    r = run("shaders", os.path.join(SCENES, "diffuse_only.toml"), "--features")
    assert r.returncode == 0
    assert "specular            none" in r.stdout


def test_view_without_display_says_so(tmp_path):
    r = run("view", DEFAULT)
    assert r.returncode == 2
    assert "display" in r.stderr.lower() and "render" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_render_term_on_gpu_and_reference(tmp_path):
    images = {}
    for extra in ([], ["--reference"]):
        for term in ("all", "ambient", "diffuse", "specular"):
            out = tmp_path / f"{term}{len(extra)}.npy"
            r = run(
                "render",
                DEFAULT,
                "-o",
                str(tmp_path / "x.png"),
                "--npy",
                str(out),
                "--size",
                "64x48",
                "--term",
                term,
                *extra,
            )
            assert r.returncode == 0, r.stderr
            images[term, bool(extra)] = np.load(out)
    for ref in (False, True):
        full = images["all", ref]
        covered = full[..., 3] > 0
        total = sum(images[t, ref][..., :3] for t in ("ambient", "diffuse", "specular"))
        np.testing.assert_allclose(total[covered], full[covered][:, :3], rtol=0, atol=12 * 2.0**-24 * 3)


def test_render_bad_term_is_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "x.png"
    r = run("render", DEFAULT, "-o", str(out), "--term", "light:9")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--term light:9" in r.stderr
    assert not out.exists()


def test_shaders_prints_a_term_view_with_its_define():
    plain = run("shaders", DEFAULT)
    term = run("shaders", DEFAULT, "--term", "light:1")
    assert plain.returncode == term.returncode == 0
    injected = [text.split("// source 0")[0] for text in (plain.stdout, term.stdout)]  # the defines
    assert "TERM" not in injected[0]
    assert "#define TERM_VIEW 4\n#define TERM_POINT_LIGHT 0\n" in injected[1]
