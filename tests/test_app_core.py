"""The core pieces the viewer's hot reload relies on, headless (EGL): the program cache's
refresh and release, failed compiles that leave no GL object behind, and link errors
that name a line."""

from __future__ import annotations

import ctypes
import os
import shutil

import pytest

import viewer
from viewer import ShaderError, resources
from viewer.features import Features
from viewer.renderer import ProgramCache, Renderer
from viewer.renderer.glsl import compile_program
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
