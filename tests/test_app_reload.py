"""Shader hot reload in the running viewer (a real window in a private Xvfb).

Edits are made to a copy of shaders/ (the viewer's --shader-dir). Each test checks what
the window draws: the new output after a good edit, exactly the old output after a
broken one (with the error at the right file and line, in the panel and on stderr),
and recovery after the fix; then 1,000 edit cycles with the GL object count and the
process memory flat.
"""

from __future__ import annotations

import io
import os
import shutil
import time

import numpy as np
import pytest

import viewer
from viewer import reference, resources
from viewer.app.document.watch import SETTLE_NS

from app_harness import live_gl_objects, rss_bytes, session
from frames import assert_frames_agree, frame_tolerance

FRAG_OUTPUT = "    frag_color = vec4(shade_surface(v_position, n), 1.0);"
LAMBERT = "float lambert(vec3 n, vec3 l) {"


@pytest.fixture(scope="module")
def viewer_session():
    with session((160, 120)) as s:
        yield s


@pytest.fixture
def shaders(tmp_path):
    target = tmp_path / "shaders"
    shutil.copytree(resources.shader_dir(), target)
    return target


@pytest.fixture
def app(viewer_session, shaders):
    scene = viewer.scene_from_dict(
        {
            "camera": {"eye": [0.2, 0.3, 3.0]},
            "lights": [{"type": "point", "position": [2.0, 2.0, 3.0]}],
            "objects": [{"mesh": "builtin:sphere", "material": {"kd": [0.8, 0.4, 0.2], "ks": 0.5, "shininess": 30.0}}],
        }
    )
    app = viewer_session.open(scene, shader_dir=str(shaders), log=io.StringIO())
    yield app
    assert app.ctx.error == "GL_NO_ERROR"
    viewer_session.close_app()


def edit(path, old, new):
    text = path.read_text()
    assert old in text, f"{old!r} not in {path.name}"
    path.write_text(text.replace(old, new, 1))


def line_of(path, text) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), start=1) if text in line)


def reload(session, app) -> None:
    """Poll until the watcher has seen the edit and a reload was attempted, then draw."""
    attempts = app.reloader.attempts
    # The watcher leaves a file alone for 2 ms after its last write (a save in progress);
    # wait that out so the edits of several files in a row are one reload.
    time.sleep(SETTLE_NS / 1e9 + 0.003)
    for _ in range(400):
        app.poll()
        if app.reloader.attempts > attempts:
            break
        time.sleep(0.001)
    for _ in range(5):
        app.poll()
    assert app.reloader.attempts == attempts + 1, ("the edit was not seen (or seen twice)", app.reloader.history)
    session.pump()


def polls(app, n=5):
    for _ in range(n):
        time.sleep(0.002)
        app.poll()


def test_an_edit_shows_on_the_next_frame(viewer_session, app, shaders):
    before = app.view_image()
    generation = app.reloader.generation
    edit(shaders / "mesh.frag", FRAG_OUTPUT, "    frag_color = vec4(0.5 * shade_surface(v_position, n), 1.0);")
    reload(viewer_session, app)
    after = app.view_image()
    assert app.reloader.generation == generation + 1 and app.reloader.errors == []
    assert app.reloader.history[-1].files == ["mesh.frag"]
    covered = before[..., 3] > 0
    assert covered.mean() > 0.2
    # float32: a product may round differently once the compiler folds the 0.5 in: 1e-6
    np.testing.assert_allclose(after[covered][:, :3], 0.5 * before[covered][:, :3], rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(after[~covered], before[~covered])


def test_an_edit_in_an_included_file_reloads(viewer_session, app, shaders):
    before = app.view_image()
    edit(shaders / "lighting.glsl", "    return max(dot(n, l), 0.0);", "    return 0.25 * max(dot(n, l), 0.0);")
    reload(viewer_session, app)
    assert app.reloader.history[-1].files == ["lighting.glsl"] and app.reloader.errors == []
    assert not np.array_equal(before, app.view_image())
    assert "0.25 *" in app.renderer.programs.sources_of(app.view.drawn_features[0])[1].text
    # only the variant in use was compiled before the frame; the uber fallback follows on
    # the next poll, so a broken edit can still fall back to what the files now say
    assert app.reloader.history[-1].swapped == 1
    uber = viewer.derive_features(app.scene, uber=True)
    assert "0.25 *" in app.renderer.programs.sources_of(uber)[1].text


BREAKS = {
    # name: (file, text to find, replacement, text on the line the error must name)
    "syntax error": ("lighting.glsl", LAMBERT, LAMBERT + "\n    this is not glsl;", "this is not glsl"),
    "undeclared uniform": (
        "mesh.frag",
        FRAG_OUTPUT,
        "    frag_color = vec4(shade_surface(v_position, n) * exposure, 1.0);",
        "exposure",
    ),
    "link error": (
        "mesh.frag",
        "void main() {",
        "vec3 undefined_helper(vec3 x);\nvoid main() {\n    frag_color.rgb = undefined_helper(v_normal);",
        "vec3 undefined_helper(vec3 x);",
    ),
}


@pytest.mark.parametrize("kind", sorted(BREAKS))
def test_a_broken_edit_keeps_the_last_good_program(viewer_session, app, shaders, kind, capsys):
    app.reloader.log = app.log = __import__("sys").stderr  # errors go to the real stderr here
    good = app.view_image()
    name, find, replace, error_line_text = BREAKS[kind]
    path = shaders / name
    original = path.read_text()
    edit(path, find, replace)
    reload(viewer_session, app)
    np.testing.assert_array_equal(app.view_image(), good)  # the old program drew
    errors = app.reloader.errors
    assert errors, "no error reported"
    file, line, message = errors[0]
    assert (os.path.basename(file), line) == (name, line_of(path, error_line_text)), errors
    stderr = capsys.readouterr().err
    assert f"{path}:{line}: " in stderr
    viewer_session.pump()  # the panel shows the log without trouble
    # fix it differently from before: the new output appears and the error goes away
    path.write_text(original)
    edit(shaders / "mesh.frag", FRAG_OUTPUT, "    frag_color = vec4(0.5 * shade_surface(v_position, n), 1.0);")
    reload(viewer_session, app)
    assert app.reloader.errors == []
    fixed = app.view_image()
    covered = good[..., 3] > 0
    np.testing.assert_allclose(fixed[covered][:, :3], 0.5 * good[covered][:, :3], rtol=1e-6, atol=1e-7)


def test_a_shader_that_drops_uniforms_and_inputs_does_not_crash(viewer_session, app, shaders):
    """The compiler optimises away what a shader no longer uses (here most of the Frame
    block, the normal input and the lighting); the app must draw on."""
    edit(shaders / "mesh.frag", FRAG_OUTPUT, "    frag_color = vec4(kd.rgb, 1.0);")
    edit(
        shaders / "mesh.vert", "    v_normal = mat3(normal_matrix) * in_normal;", "    v_normal = vec3(0.0, 0.0, 1.0);"
    )
    reload(viewer_session, app)
    vert, frag = app.renderer.programs.sources_of(app.view.drawn_features[0])
    assert "kd.rgb" in frag.text and "v_normal = vec3(0.0, 0.0, 1.0);" in vert.text
    assert "in_normal" not in app.renderer.programs.cached(app.view.drawn_features[0])  # dropped by the compiler
    assert app.reloader.errors == []
    image = app.view_image()
    covered = image[..., 3] > 0
    assert covered.mean() > 0.2
    np.testing.assert_array_equal(
        image[covered][:, :3], np.broadcast_to(np.float32([0.8, 0.4, 0.2]), (covered.sum(), 3))
    )
    # the user deletes a block member the app still writes: the layout shifts, nothing crashes
    edit(shaders / "frame.glsl", "    vec4 eye_attenuation;  // F0, F1, F2 of F_eye\n", "")
    edit(shaders / "mesh.frag", "    frag_color = vec4(kd.rgb, 1.0);", FRAG_OUTPUT)
    reload(viewer_session, app)
    assert app.reloader.errors == [] and app.ctx.error == "GL_NO_ERROR"
    assert np.isfinite(app.view_image()).all()


def test_a_new_variant_while_the_shader_is_broken_draws_with_the_uber_fallback(viewer_session, app, shaders):
    path = shaders / "lighting.glsl"
    original = path.read_text()
    edit(path, LAMBERT, LAMBERT + "\n    this is not glsl;")
    reload(viewer_session, app)
    assert app.reloader.errors
    # Gouraud needs a variant never compiled: the broken files cannot give it
    assert app.controls.set("render.shading", "vertex")
    viewer_session.pump()
    assert [f.uber for f in app.view.drawn_features] == [True]
    gpu = app.view_image()
    ref, buffers = reference.render_buffers(
        app.scene, size=app.area.view_size, features=app.features(), camera=app.camera
    )
    assert_frames_agree(gpu, ref, buffers, frame_tolerance(app.scene))
    path.write_text(original)
    reload(viewer_session, app)
    viewer_session.pump()
    assert app.reloader.errors == []
    assert [f.uber for f in app.view.drawn_features] == [False] and app.view.drawn_features[0].shading == "vertex"


def test_a_variant_that_fails_alone_is_said_in_the_log_and_the_status_bar(viewer_session, shaders):
    """A folder whose diffuse variant does not compile while the scene's union does (a matte and
    a shiny sphere): the view draws as with the shipped shaders (the union's program draws the
    matte one), the log says it in one line, and the status bar shows the error as the variant's."""
    from viewer.app.ui.status import build_status
    from viewer.bench.mixed_scenes import plane_and_sphere

    path = shaders / "mesh.frag"
    head, _, rest = path.read_text().partition("\n")
    scene = plane_and_sphere((160, 120))
    stock = viewer_session.open(scene, log=io.StringIO())
    good = stock.view_image()
    path.write_text(f"{head}\n#if SPECULAR_MODEL == 0\n#error no lobe\n#endif\n{rest}")
    app = viewer_session.open(scene, shader_dir=str(shaders), log=io.StringIO())
    try:
        np.testing.assert_array_equal(app.view_image(), good)
        warned = [line for line in app.log.getvalue().splitlines() if "no lobe" in line]
        assert len(warned) == 1 and warned[0].startswith("warning: the mesh variant 'ambient + diffuse, no lobe"), (
            warned
        )
        assert app.reloader.errors == []  # the union compiled: the reloader alone never heard of it
        errors = build_status(app).shader_errors
        assert errors == [
            "mesh.frag:3: preprocessor error: #error no lobe (the 'ambient + diffuse, no lobe (k_s = 0)' variant:"
            " the scene's program draws it)"
        ], errors
        assert build_status(app).latest.text == errors[0]
        assert app.ctx.error == "GL_NO_ERROR"
    finally:
        viewer_session.close_app()


def test_saves_are_seen_once_and_touches_not_at_all(viewer_session, app, shaders):
    path = shaders / "frame.glsl"
    attempts = app.reloader.attempts
    os.utime(path)  # touched, same content
    path.write_text(path.read_text())  # rewritten, same content
    polls(app)
    assert app.reloader.attempts == attempts
    edit(path, "vec3 shade_surface(vec3 p, vec3 n) {", "vec3 shade_surface(vec3 p, vec3 n) {  // edited")
    polls(app)
    assert app.reloader.attempts == attempts + 1
    # a second save inside the same timestamp tick and with the same size is still seen
    stat = os.stat(path)
    edit(path, "// edited", "// EDITED")
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    polls(app)
    assert app.reloader.attempts == attempts + 2
    # an editor's in-place save (truncate, then write) is one reload, not a broken one first
    text = path.read_text()
    path.write_text("")
    polls(app, 3)
    path.write_text(text.replace("// EDITED", "// edited again"))
    polls(app)
    assert app.reloader.attempts == attempts + 3 and app.reloader.errors == []


CYCLE = [
    ("good", None),
    ("syntax error", BREAKS["syntax error"]),
    ("good", None),
    ("link error", BREAKS["link error"]),
    ("good", None),
    ("undeclared uniform", BREAKS["undeclared uniform"]),
    ("good", None),
    ("dropped uniforms", ("mesh.frag", FRAG_OUTPUT, "    frag_color = vec4(kd.rgb, 1.0);", None)),
]


# Issue 8: 1,000 cycles alternating good, syntax-error, link-error and uniform-missing versions;
# the first 200 warm up (every kind seen many times, Mesa's shader cache filled).
RELOAD_CYCLES = 1000
WARM_UP = 200


def test_1000_reload_cycles_leave_gl_objects_and_memory_flat(viewer_session, app, shaders):
    originals = {name: (shaders / name).read_text() for name in ("mesh.frag", "lighting.glsl")}
    gl_counts, rss = {}, {}
    for cycle in range(RELOAD_CYCLES):
        kind, change = CYCLE[cycle % len(CYCLE)]
        # each cycle differs from the last (a real compile and link every time); four versions
        # of each kind, so after the first rounds Mesa's shader cache spares llvmpipe's JIT
        for name, text in originals.items():
            (shaders / name).write_text(text + f"\n// version {cycle % 32}\n")
        if change is not None:
            edit(shaders / change[0], change[1], change[2])
        reload(viewer_session, app)
        assert bool(app.reloader.errors) == (kind in BREAKS), (cycle, kind, app.reloader.errors)
        if cycle in (WARM_UP - 1, RELOAD_CYCLES - 1):  # after warm-up, and at the end
            gl_counts[cycle], rss[cycle] = live_gl_objects(), rss_bytes()
    assert gl_counts[RELOAD_CYCLES - 1] == gl_counts[WARM_UP - 1]
    # Margin: keeping the replaced programs (release disabled) grew RSS by ~1.1 MiB per good
    # reload on llvmpipe, ~0.5 GiB over the 500 good reloads among these 800 cycles; with them released the growth
    # measured 0.7 MiB, plus one-off steps of up to 11 MiB that then stayed flat (seen while
    # other processes loaded the 2 cores), so 24 MiB separates noise from a leak.
    growth = rss[RELOAD_CYCLES - 1] - rss[WARM_UP - 1]
    print(
        f"\nreload cycles {WARM_UP}..{RELOAD_CYCLES}: GL objects {gl_counts[WARM_UP - 1]} -> "
        f"{gl_counts[RELOAD_CYCLES - 1]}, RSS {rss[WARM_UP - 1] / 2**20:.1f} -> {rss[RELOAD_CYCLES - 1] / 2**20:.1f} MiB"
    )
    assert growth < 24 * 2**20, f"RSS grew {growth / 2**20:.1f} MiB over {RELOAD_CYCLES - WARM_UP} reload cycles"
