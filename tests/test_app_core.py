"""The core pieces the viewer's hot reload relies on, headless (EGL): the program cache's
refresh and release, failed compiles that leave no GL object behind, and link errors
that name a line."""

from __future__ import annotations

import ctypes
import dataclasses
import os
import shutil

import numpy as np
import pytest

import viewer
from viewer import ShaderError, resources
from viewer.features import Features
from viewer.renderer import ProgramCache, Renderer
from viewer.renderer.glsl import compile_program
from viewer.renderer.policy import choose_policy
from viewer.renderer.programs import program_sources


@pytest.fixture
def shader_copy(tmp_path):
    target = tmp_path / "shaders"
    shutil.copytree(resources.shader_dir(), target)
    return target


def _gl(name, restype, *argtypes):
    egl = ctypes.CDLL("libEGL.so.1")
    egl.eglGetProcAddress.restype, egl.eglGetProcAddress.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
    return ctypes.CFUNCTYPE(restype, *argtypes)(egl.eglGetProcAddress(name.encode()))


def live_programs_and_shaders(gl_ctx) -> int:
    """Program and shader objects alive, asked of GL (names up to a fresh one; Mesa counts up)."""
    is_program = _gl("glIsProgram", ctypes.c_ubyte, ctypes.c_uint)
    is_shader = _gl("glIsShader", ctypes.c_ubyte, ctypes.c_uint)
    probe = gl_ctx.program(vertex_shader="#version 330 core\nvoid main() { gl_Position = vec4(0.0); }")
    limit = probe.glo + 64
    probe.release()
    return sum(1 for name in range(1, limit) if is_program(name) or is_shader(name))


def test_failed_compiles_leave_no_gl_objects(gl_ctx, shader_copy):
    path = shader_copy / "lighting.glsl"
    path.write_text(
        path.read_text().replace("float lambert(vec3 n, vec3 l) {", "float lambert(vec3 n, vec3 l) {\n    not glsl;", 1)
    )
    vert, frag = program_sources(Features(), "mesh", str(shader_copy))
    before = live_programs_and_shaders(gl_ctx)
    for _ in range(20):
        with pytest.raises(ShaderError) as info:
            compile_program(gl_ctx, vert, frag)
    # moderngl alone leaks the program (and a stage that did compile) per failure: +20 here
    assert live_programs_and_shaders(gl_ctx) == before
    # both stages include the broken file: both report it, at the same line
    errors = {(os.path.basename(f), line) for f, line, _ in info.value.errors}
    line = path.read_text().splitlines().index("    not glsl;") + 1
    assert errors == {("lighting.glsl", line)}


def test_link_errors_name_the_line_of_the_identifier(gl_ctx, shader_copy):
    path = shader_copy / "mesh.frag"
    text = path.read_text().replace(
        "void main() {",
        "vec3 undefined_helper(vec3 x);\nvoid main() {\n    frag_color.rgb = undefined_helper(v_normal);",
        1,
    )
    path.write_text(text)
    vert, frag = program_sources(Features(), "mesh", str(shader_copy))
    with pytest.raises(ShaderError) as info:
        compile_program(gl_ctx, vert, frag)
    file, line, message = info.value.errors[0]
    assert info.value.stage == "link" and "undefined_helper" in message
    assert (file, line) == (str(path), text.splitlines().index("vec3 undefined_helper(vec3 x);") + 1)


def test_refresh_swaps_or_keeps_the_last_good_program_and_retain_releases(gl_ctx, shader_copy):
    cache = ProgramCache(gl_ctx, str(shader_copy))
    one, two = Features(point_lights=1), Features(point_lights=2)
    a, b = cache.get(one), cache.get(two)
    assert cache.cached(one) is a and cache.refresh(one) is a  # unchanged text: the same program
    path = shader_copy / "mesh.frag"
    good = path.read_text()
    path.write_text(good.replace("void main() {", "void main() {\n    broken", 1))
    with pytest.raises(ShaderError):
        cache.refresh(one)
    assert cache.cached(one) is a  # the last good one stays
    path.write_text(good + "\n// edited\n")
    new = cache.refresh(one)
    assert new is not a and cache.cached(one) is new
    released = []
    assert cache.retain([one], on_release=released.append) == 2  # a (replaced) and b (not kept)
    assert {id(p) for p in released} == {id(a), id(b)} and cache.cached(two) is None
    assert {os.path.basename(f) for f in cache.watched_files()} == {
        "mesh.vert",
        "mesh.frag",
        "lighting.glsl",
        "frame.glsl",
        "material.glsl",
        "texture.glsl",
    }
    cache.release()


def test_renderer_retain_programs_releases_their_vertex_arrays(gl_ctx, headless, shader_copy, tiny_scene):
    renderer = Renderer(gl_ctx, str(shader_copy))
    # the session's target: releasing a bound framebuffer here would leave moderngl re-binding
    # a deleted name later (GL_INVALID_OPERATION in some other test)
    headless.target((32, 24))[0].use()
    features = viewer.derive_features(tiny_scene)
    renderer.draw(tiny_scene, (32, 24), features)
    gpu = renderer.gpu_mesh(tiny_scene.objects[0].geometry)
    assert len(gpu.vaos) == 1
    (shader_copy / "mesh.frag").write_text((shader_copy / "mesh.frag").read_text() + "\n// edited\n")
    renderer.programs.refresh(features)
    renderer.draw(tiny_scene, (32, 24), features)
    assert len(gpu.vaos) == 2  # old and new program
    assert renderer.retain_programs([features]) == 1
    assert len(gpu.vaos) == 1
    renderer.release()


def test_the_program_cache_is_bounded_least_recently_used_first_never_a_pinned_one(gl_ctx):
    """Past ``capacity`` the least recently used program goes (a use is a ``get``), with
    ``on_release`` first (its VAOs); a pinned one stays however old, and so does every
    program the draw in progress got (begin_draw: each draw begins so); an evicted variant
    compiles again when next asked for."""
    released = []
    cache = ProgramCache(gl_ctx, capacity=2, on_release=released.append)
    one, two, three, four = (Features(point_lights=n) for n in (1, 2, 3, 4))

    def drawn(*variants):  # one draw asking for these variants
        cache.begin_draw()
        return [cache.get(f) for f in variants]

    a, b, c = drawn(one, two, three)  # a draw needing more than capacity gets them all
    assert released == [] and len(cache._by_text) == 3
    assert drawn(one) == [a] and released == []  # a hit evicts nothing: only a compile does
    cache.pin("test", [two])
    (d,) = drawn(four)  # back within the bound: three and one are the least recent; two is pinned
    assert released == [c, a] and cache.evicted == 2 and len(cache._by_text) == 2
    assert cache.cached(two) is b and cache.cached(four) is d and cache.cached(one) is None
    (again,) = drawn(one)  # compiled again; four, the least recent unpinned, goes
    assert released == [c, a, d] and cache.cached(one) is again and cache.cached(two) is b
    assert gl_ctx.error == "GL_NO_ERROR"
    cache.release()


def test_an_evicted_program_takes_its_vertex_arrays_and_the_pixels_stay(gl_ctx, headless, tiny_scene):
    renderer = Renderer(gl_ctx)
    renderer.programs.capacity = 1
    target = headless.target((32, 24))[0]
    target.use()
    phong, blinn = (viewer.derive_features(tiny_scene, specular=s) for s in ("phong", "blinn"))
    frames = []
    for features in (phong, blinn, phong):
        target.clear()
        renderer.draw(tiny_scene, (32, 24), features)
        frames.append(np.frombuffer(target.read(components=4, dtype="f4"), "f4"))
        gpu = renderer.gpu_mesh(tiny_scene.objects[0].geometry)
        assert len(gpu.vaos) == 1 and len(renderer.programs._by_text) == 1
    assert renderer.programs.evicted == 2
    np.testing.assert_array_equal(frames[2], frames[0])
    assert not np.array_equal(frames[1], frames[0])  # the two variants draw differently
    assert gl_ctx.error == "GL_NO_ERROR"
    renderer.release()


def test_an_evicted_deferred_program_takes_its_full_screen_pass(gl_ctx, headless, tiny_scene):
    """Deferred shading's full-screen passes are kept by program: one whose program is
    released (evicted, or dropped by a hot reload) goes with it, and the pixels stay."""
    renderer = Renderer(gl_ctx, policy=dataclasses.replace(choose_policy(gl_ctx), deferred=True))
    renderer.programs.capacity = 2
    target = headless.target((32, 24))[0]
    target.use()
    phong, blinn = (viewer.derive_features(tiny_scene, specular=s) for s in ("phong", "blinn"))
    frames = []
    for features in (phong, blinn, phong):
        target.clear()
        renderer.draw(tiny_scene, (32, 24), features, target=target)
        frames.append(np.frombuffer(target.read(components=4, dtype="f4"), "f4"))
        alive = {id(p) for p in renderer.programs._by_text.values()}
        assert set(renderer.deferred._fullscreen) <= alive
    assert renderer.programs.evicted >= 2
    np.testing.assert_array_equal(frames[2], frames[0])
    assert gl_ctx.error == "GL_NO_ERROR"
    renderer.release()


def test_the_viewers_variants_in_use_its_fallback_and_the_prewarmed_are_pinned(gl_ctx, headless, tiny_scene):
    from viewer.app.controls import ViewOptions
    from viewer.app.document.reload import ShaderReloader
    from viewer.app.gl.prewarm import Prewarmer, likely_variants

    renderer = Renderer(gl_ctx)
    renderer.programs.capacity = 1
    reloader = ShaderReloader(renderer)
    uber, drawn = viewer.derive_features(tiny_scene, uber=True), viewer.derive_features(tiny_scene)
    reloader.warm_fallback(uber)
    reloader.set_in_use([drawn])
    assert reloader.resolve(drawn) == drawn
    prewarmer = Prewarmer(gl_ctx, renderer, reloader)
    assert prewarmer.step(tiny_scene, tiny_scene.camera, ViewOptions(), samples=1)  # warms the first likely one
    headless.target((32, 24))[0].use()  # not the prewarmer's target, released below
    warmed = likely_variants(tiny_scene, uber=False)[0]
    kept = [renderer.programs.cached(f) for f in (uber, drawn, warmed)]
    assert None not in kept
    for other in (Features(point_lights=2), Features(point_lights=3)):
        renderer.programs.begin_draw()  # as each frame's draw does
        renderer.programs.get(other)
    assert [renderer.programs.cached(f) for f in (uber, drawn, warmed)] == kept
    assert renderer.programs.cached(Features(point_lights=2)) is None
    assert gl_ctx.error == "GL_NO_ERROR"
    prewarmer.release()
    renderer.release()
