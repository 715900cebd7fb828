"""OpenGL driver choice: viewer.context's driver switch, render --info, the suites' coverage on
every driver (conftest.DRIVER_SUITES), and scripts/gpu_check.sh run end to end (quick, llvmpipe)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np

from conftest import DEFAULT_DRIVERS, ROOT, SCENES, scene_id, shipped_scenes

DEFAULT = os.path.join(SCENES, "default.toml")
HARD = os.path.join(ROOT, "tests", "scenes", "hard")


def clean_env(**extra):
    """The environment without a display or a driver choice, plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "GALLIUM_DRIVER", "VIEWER_GL_DRIVER")}
    return dict(env, **extra)


def python(*args, env=None, timeout=300):
    env = env or clean_env()
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT, env=env, timeout=timeout)


SWITCH = r"""
import os
from viewer.context import create_headless_context, driver_name
from viewer.errors import ContextError
a = create_headless_context()
print("auto", driver_name(a))
try:
    create_headless_context("softpipe")
except ContextError as exc:
    print("refused", exc)
a.release()
b = create_headless_context("softpipe")
print("softpipe", driver_name(b), os.environ.get("GALLIUM_DRIVER"))
c = create_headless_context()          # auto while softpipe lives: the same display
print("auto-while-live", driver_name(c))
b.release(); c.release()
print("auto-after", driver_name(create_headless_context()))
try:
    create_headless_context("glide")
except ContextError as exc:
    print("unknown", exc)
"""


def test_context_switches_driver_only_when_no_context_lives():
    r = python("-c", SWITCH)
    assert r.returncode == 0, r.stderr
    out = dict(line.split(" ", 1) for line in r.stdout.splitlines())
    assert out["auto"].startswith("llvmpipe")
    assert "runs llvmpipe with 1 live context(s); release them before switching to softpipe" in out["refused"]
    assert out["softpipe"] == "softpipe None"  # GALLIUM_DRIVER is set only while the display is made
    assert out["auto-while-live"] == "softpipe"
    assert out["auto-after"].startswith("llvmpipe")
    assert out["unknown"] == "driver: unknown OpenGL driver 'glide' (choose auto, llvmpipe, softpipe)"


def test_render_info_names_the_renderer_in_one_line(tmp_path):
    png = tmp_path / "x.png"
    base = ["-m", "viewer", "render", DEFAULT, "-o", str(png), "--size", "32x24", "--info"]
    for extra, variable, renderer in (
        ([], None, "llvmpipe"),
        (["--driver", "softpipe"], None, "softpipe"),
        ([], "softpipe", "softpipe"),
        (["--driver", "llvmpipe"], "softpipe", "llvmpipe"),
    ):
        r = python(*base, *extra, env=clean_env(**({"VIEWER_GL_DRIVER": variable} if variable else {})))
        assert r.returncode == 0 and r.stderr == "", r.stderr
        lines = r.stdout.splitlines()
        assert len(lines) == 1 and re.fullmatch(rf"renderer: {renderer}\b.* \| OpenGL \d\.\d.* \| .+", lines[0]), lines
        assert re.search(r" \| backend: egl \| policy: software$", lines[0]), lines
        assert png.stat().st_size > 0
        png.unlink()
    r = python(*base, env=clean_env(VIEWER_GL_DRIVER="glide"))
    assert r.returncode == 2 and not png.exists()
    assert r.stderr == "error: VIEWER_GL_DRIVER: unknown OpenGL driver 'glide' (choose auto, llvmpipe, softpipe)\n"


NO_EGL = {"GLCONTEXT_LINUX_LIBEGL": "/nonexistent/libEGL.so.1"}  # glcontext's egl backend reads it


def test_without_egl_render_takes_the_display_and_draws_the_egl_frame(tmp_path):
    # The same llvmpipe (and softpipe) draws through EGL and through GLX on an Xvfb display, so
    # the frames are compared bit for bit; only the context backend differs.
    from viewer.app.xvfb import private_display

    with private_display() as display:
        for driver in ("llvmpipe", "softpipe"):
            frames = {}
            for backend, extra in (("egl", {}), ("glx", NO_EGL)):
                npy = tmp_path / f"{driver}-{backend}.npy"
                r = python(
                    "-m",
                    "viewer",
                    "render",
                    DEFAULT,
                    "-o",
                    str(tmp_path / "x.png"),
                    "--npy",
                    str(npy),
                    "--size",
                    "96x72",
                    "--driver",
                    driver,
                    "--info",
                    env=clean_env(DISPLAY=display, **extra),
                )
                assert r.returncode == 0 and r.stderr == "", r.stderr
                assert re.fullmatch(
                    rf"renderer: {driver}\b.* \| backend: {backend} \| policy: software", r.stdout.strip()
                ), r.stdout
                frames[backend] = np.load(npy)
            assert frames["egl"][..., 3].any()  # the object is drawn
            assert np.array_equal(frames["egl"], frames["glx"]), driver


def test_with_no_backend_the_error_names_each_one_tried(tmp_path):
    png = tmp_path / "x.png"
    r = python("-m", "viewer", "render", DEFAULT, "-o", str(png), "--size", "32x24", env=clean_env(**NO_EGL))
    assert r.returncode == 2 and not png.exists()
    assert r.stderr == (
        "error: cannot create a headless OpenGL context (tried EGL: /nonexistent/libEGL.so.1 not "
        "loaded; GLX: no X display (DISPLAY is not set)); install Mesa's EGL and GL drivers "
        "(Debian: apt-get install libegl1 libgl1-mesa-dri)\n"
    ), r.stderr


def test_headless_backends_are_tried_egl_first_then_the_platforms_own():
    from viewer.context import headless_backends

    assert headless_backends("Linux") == ["egl", "glx"]
    assert headless_backends("Darwin") == ["egl", "cgl"]
    assert headless_backends("Windows") == ["egl", "wgl"]


def test_every_shipped_scene_and_hard_case_runs_on_every_driver():
    r = python(
        "-m",
        "pytest",
        "-q",
        "--collect-only",
        "-p",
        "no:cacheprovider",
        "tests/test_frames.py",
        "tests/test_stability_frames.py",
        "tests/test_stability_lighting.py",
        "tests/test_lighting.py",
        "tests/test_features.py",
        "tests/test_render_paths.py",
        "tests/test_variants.py",
        timeout=120,
    )
    assert r.returncode == 0, r.stdout[-3000:]
    ids = r.stdout.splitlines()
    hard = sorted(f[:-5] for f in os.listdir(HARD) if f.endswith(".toml"))
    for driver in DEFAULT_DRIVERS.split(","):
        for name in map(scene_id, shipped_scenes()):
            for variant in ("phong-fragment", "phong-vertex", "blinn-fragment", "blinn-vertex"):
                assert f"tests/test_frames.py::test_gpu_matches_reference[{driver}-{name}-{variant}]" in ids
                assert (
                    f"tests/test_stability_frames.py::test_hard_scene_gpu_matches_reference[{driver}-"
                    f"{hard[0]}-{variant}]" in ids
                )
        for name in hard:
            assert sum(f"test_hard_scene_gpu_matches_reference[{driver}-{name}-" in i for i in ids) == 4, name
        for test in (
            "test_stability_lighting.py::test_glsl_twin_matches_float64_on_hard_inputs",
            "test_lighting.py::test_glsl_and_numpy_twins_agree",
        ):
            assert f"tests/{test}[{driver}]" in ids
        # conftest.DRIVER_TESTS: per-object variants (mixed scenes, the shipped ones) on each driver too
        assert (
            f"tests/test_variants.py::test_mixed_scenes_bit_equal_and_agree_with_the_reference[{driver}-plane_and_sphere]"
            in ids
        )
        assert sum(f"test_shipped_scenes_are_bit_equal_per_object_and_per_scene[{driver}-" in i for i in ids) == len(
            shipped_scenes()
        )


def test_gpu_check_script_writes_its_report(tmp_path):
    report = tmp_path / "check" / "report.md"
    r = subprocess.run(
        ["sh", os.path.join(ROOT, "scripts", "gpu_check.sh"), "--quick", "--out", str(report)],
        capture_output=True,
        text=True,
        timeout=480,
        env=clean_env(),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    text = report.read_text()
    assert re.search(r"^- GL renderer \(auto\): llvmpipe .*\| OpenGL 4\.5", text, re.M), text[:500]
    for step in (
        "render --info",
        "frame, stability and GLSL-twin suites",
        "speed study",
        "hot-reload latency",
        "render policy measurements",
    ):
        assert re.search(rf"^- {step}.*: passed, \d+ s$", text, re.M), step
    assert re.search(r"^pytest: \d+ passed", text, re.M)
    for suite in ("frames", "stability_frames", "stability_lighting", "lighting"):
        match = re.search(rf"^\| {suite} \| .* \| ([0-9.e+-]+) \(", text, re.M)
        assert match and float(match.group(1)) >= 0.0, suite
    for name in map(scene_id, shipped_scenes()):
        assert re.search(rf"^\| {name} \| [0-9.]+ \| [0-9.]+ \|", text, re.M), name  # frame times
    assert re.search(r"^\| plane_and_sphere \| \d+x\d+ \| [0-9.]+ \| [0-9.]+ \| [0-9.]+x \|", text, re.M)  # per object
    assert re.search(r"save -> first frame with the new program: median [0-9.]+ ms", text)
    # the render policy's decisions, one row per mesh, and every figure in policy.json beside the report
    assert re.search(r"^renderer: llvmpipe .*; policy chosen: software; frame 256x192", text, re.M), text[-2000:]
    for faces in ("65,536", "262,144"):
        assert re.search(
            rf"^\| {faces} \| [0-9.]+ / [0-9.]+ \| .* \| filter_pays_still=(True|False), .*"
            rf"stand_in_needed=(True|False), .*upload_step_mib=\d+, "
            rf"hardware_trial_filters=(True|False|None) \|$",
            text,
            re.M,
        ), faces
    figures = json.loads((tmp_path / "check" / "policy.json").read_text())
    assert figures["policy"] == "software" and [m["faces"] for m in figures["meshes"]] == [65_536, 262_144]
    assert all(m["exact"]["first_gpu_ms"] > 0 and m["uploads"]["by_step_mib"] for m in figures["meshes"])
    assert oct(report.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# -- OpenGL 4.1 core, all macOS offers: Mesa told to offer no more (read when a context is made) ------

GL41 = {"MESA_GL_VERSION_OVERRIDE": "4.1", "MESA_GLSL_VERSION_OVERRIDE": "410"}

SHIPPED_FRAMES = r"""
import sys
import numpy as np
from viewer.context import create_headless_context
from viewer.errors import ContextError
from viewer.renderer import HeadlessRenderer
from viewer.io.scene_load import load_scene
ctx = create_headless_context(require=int(sys.argv[2]))
frames = {}
with HeadlessRenderer(ctx=ctx) as r:
    for path in sys.argv[3:]:
        frames[path] = r.render(load_scene(path), size=(128, 96))
        assert ctx.error == "GL_NO_ERROR", (path, ctx.error)
np.savez(sys.argv[1], **{str(i): frames[p] for i, p in enumerate(sys.argv[3:])})
print(ctx.version_code)
try:
    create_headless_context(require=ctx.version_code + 10)
except ContextError as exc:
    print(exc)
"""


def test_every_shipped_scene_renders_under_gl_4_1_core_as_under_4_5(tmp_path):
    # The shaders are GLSL 3.30 and the renderer calls nothing past GL 3.3 (docs/drivers.md has
    # the audit), so llvmpipe draws the same frames whatever version it is told to offer.
    scenes = shipped_scenes()
    versions = {}
    for label, extra, require in (("4.5", {}, "330"), ("4.1", GL41, "410")):
        r = python("-c", SHIPPED_FRAMES, str(tmp_path / f"{label}.npz"), require, *scenes, env=clean_env(**extra))
        assert r.returncode == 0, r.stderr[-3000:]
        versions[label] = r.stdout.splitlines()
    assert versions["4.5"][0] == "450" and versions["4.1"][0] == "410"
    # asked for more than it offers, each backend refuses (GLX: no display in this environment)
    assert re.fullmatch(
        r"no OpenGL 4\.2 core context \(tried EGL: .*eglCreateContext.*; GLX: no X display "
        r"\(DISPLAY is not set\)\); OpenGL 4\.2 or newer is required",
        versions["4.1"][1],
    ), versions
    full, core41 = np.load(tmp_path / "4.5.npz"), np.load(tmp_path / "4.1.npz")
    for i, path in enumerate(scenes):
        assert full[str(i)][..., 3].any(), path
        assert np.array_equal(full[str(i)], core41[str(i)]), path


VIEWER_WINDOW = r"""
import sys
import numpy as np
sys.path.insert(0, "tests")
from app_harness import session
import viewer
with session((640, 480)) as s:
    app = s.open(viewer.load_scene(sys.argv[2]), frames=6)
    assert app.ctx.error == "GL_NO_ERROR", app.ctx.error
    np.save(sys.argv[1], s.screen())
    print(app.ctx.version_code, int(app.panel.rects["status"][1]))
"""


def test_the_viewer_opens_under_gl_4_1_core_and_shows_what_4_5_shows(tmp_path):
    screens, tops = {}, {}
    for label, extra in (("4.5", {}), ("4.1", GL41)):
        r = python("-c", VIEWER_WINDOW, str(tmp_path / f"{label}.npy"), DEFAULT, env=clean_env(**extra))
        assert r.returncode == 0, r.stderr[-3000:]
        version, tops[label] = map(int, r.stdout.split())
        assert version == int(label.replace(".", "")) * 10
        screens[label] = np.load(tmp_path / f"{label}.npy")
    top = tops["4.5"]
    assert tops["4.1"] == top and 0 < top < 480
    # the panel and the 3D view, pixel for pixel; below them the status bar shows measured times
    assert np.array_equal(screens["4.5"][:top], screens["4.1"][:top])
    assert (screens["4.1"][:top].astype(int).sum(axis=2) > 200).sum() > 10_000  # the scene and panel are drawn
