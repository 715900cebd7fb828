"""The GLSL preprocessor: includes, defines, #line mapping, errors pointing at the right file."""

from __future__ import annotations

import os
import shutil

import pytest

from viewer import ShaderError, resources
from viewer.features import Features
from viewer.renderer import ProgramCache
from viewer.renderer.glsl import ShaderSource, compile_program, source_line
from viewer.renderer.programs import program_sources


@pytest.fixture
def shader_copy(tmp_path):
    target = tmp_path / "shaders"
    shutil.copytree(resources.shader_dir(), target)
    return target


def test_version_first_then_defines_then_line(shader_copy):
    src = ShaderSource(str(shader_copy / "mesh.frag"), {"NUM_POINT_LIGHTS": "3"}, [str(shader_copy)])
    lines = src.text.splitlines()
    assert lines[0] == "#version 330 core"
    assert lines[1] == "#define NUM_POINT_LIGHTS 3"
    assert "#line 1 0" in lines
    assert [os.path.basename(f) for f in src.files] == [
        "mesh.frag",
        "lighting.glsl",
        "frame.glsl",
        "material.glsl",
        "texture.glsl",
    ]
    # each file's lines are numbered apart from every other file's (see viewer/renderer/glsl.py)
    assert "#line 100001 1" in lines and "#line 200001 2" in lines


def _lines_per_file(src: ShaderSource):
    """Follow the #line directives: which (file id, line) each output line claims to be."""
    file_id, line, out = 0, 0, []
    for text in src.text.splitlines():
        if text.startswith("#line "):
            _, ln, fid = text.split()
            file_id, line = source_line(int(fid), int(ln))
            continue
        out.append((file_id, line, text))
        if line:
            line += 1
    return out


def test_line_directives_map_every_line_back_to_its_file(shader_copy):
    src = ShaderSource(str(shader_copy / "mesh.frag"), Features().defines(), [str(shader_copy)])
    originals = {i: open(f).read().splitlines() for i, f in enumerate(src.files)}
    checked = 0
    for file_id, line, text in _lines_per_file(src):
        if line == 0:
            continue  # #version and defines, before the first #line
        original = originals[file_id][line - 1]
        if original.lstrip().startswith(("#include", "#version")):
            continue  # replaced by the included text / moved first
        assert text == original, (src.files[file_id], line)
        checked += 1
    assert checked > 150


@pytest.mark.parametrize(
    "target,marker",
    [
        ("lighting.glsl", "float lambert(vec3 n, vec3 l) {"),
        ("mesh.frag", "void main() {"),
        ("frame.glsl", "vec3 shade_surface(vec3 p, vec3 n) {"),
    ],
)
def test_compile_error_points_at_the_edited_file_and_line(gl_ctx, shader_copy, target, marker):
    path = shader_copy / target
    lines = path.read_text().splitlines()
    index = next(i for i, text in enumerate(lines) if text.startswith(marker))
    lines.insert(index + 1, "    this is not glsl;")
    path.write_text("\n".join(lines) + "\n")
    vert, frag = program_sources(Features(), "mesh", str(shader_copy))
    with pytest.raises(ShaderError) as info:
        compile_program(gl_ctx, vert, frag)
    first = info.value.errors[0]
    assert os.path.basename(first[0]) == target
    assert first[1] == index + 2, info.value.errors  # 1-based line of the inserted text
    assert f"{path}:{index + 2}:" in str(info.value)


def test_missing_include_and_missing_version(shader_copy):
    (shader_copy / "broken.frag").write_text('#version 330 core\n#include "nothere.glsl"\n')
    with pytest.raises(ShaderError, match=r"broken.frag:2: #include \"nothere.glsl\": file not found"):
        ShaderSource(str(shader_copy / "broken.frag"))
    (shader_copy / "nover.frag").write_text("void main() {}\n")
    with pytest.raises(ShaderError, match="missing #version"):
        ShaderSource(str(shader_copy / "nover.frag"))


def test_circular_include(shader_copy):
    (shader_copy / "a.glsl").write_text('#include "b.glsl"\n')
    (shader_copy / "b.glsl").write_text('#include "a.glsl"\n')
    (shader_copy / "c.frag").write_text('#version 330 core\n#include "a.glsl"\n')
    with pytest.raises(ShaderError, match="circular include"):
        ShaderSource(str(shader_copy / "c.frag"))


def test_program_cache_keys_on_sources_and_defines(gl_ctx, shader_copy):
    cache = ProgramCache(gl_ctx, str(shader_copy))
    a = cache.get(Features(point_lights=1))
    assert cache.get(Features(point_lights=1)) is a
    b = cache.get(Features(point_lights=2))
    assert b is not a
    # same defines after invalidation, same text: the compiled program is reused
    cache.invalidate()
    assert cache.get(Features(point_lights=1)) is a
    # an edit changes the text: a new program
    path = shader_copy / "lighting.glsl"
    path.write_text(path.read_text() + "\n// edited\n")
    cache.invalidate()
    assert cache.get(Features(point_lights=1)) is not a
    assert {os.path.basename(f) for f in cache.watched_files()} == {
        "mesh.vert",
        "mesh.frag",
        "lighting.glsl",
        "frame.glsl",
        "material.glsl",
        "texture.glsl",
    }
    cache.release()


# Each kind of compiler and linker message, made in lighting.glsl (included by both stages):
# (what to put in place of lambert's body line, the text on the line the error must name).
LIGHTING_BODY = "    return max(dot(n, l), 0.0);"
MESSAGE_KINDS = {
    "syntax error": ("    return max(dot(n, l), 0.0)\n    oops;", "    oops;"),
    "undeclared identifier": ("    return max(dot(n, undeclared_thing), 0.0);", "undeclared_thing"),
    "type mismatch": ("    vec2 wrong = n;\n    return max(dot(n, l), 0.0);", "vec2 wrong = n;"),
    "wrong argument count": ("    return max(dot(n, l, l), 0.0);", "dot(n, l, l)"),
    "redefinition": ("    float n = 1.0;\n    return max(dot(l, l), 0.0);", "float n = 1.0;"),
}


@pytest.mark.parametrize("kind", sorted(MESSAGE_KINDS))
def test_every_message_kind_names_the_included_file_once(gl_ctx, shader_copy, kind):
    """Mesa reports source string 0 for some of these; the line numbers still name the file."""
    replacement, marker = MESSAGE_KINDS[kind]
    path = shader_copy / "lighting.glsl"
    text = path.read_text()
    assert LIGHTING_BODY in text
    path.write_text(text.replace(LIGHTING_BODY, replacement, 1))
    expected = next(i for i, line in enumerate(path.read_text().splitlines(), start=1) if marker in line)
    vert, frag = program_sources(Features(), "mesh", str(shader_copy))
    with pytest.raises(ShaderError) as info:
        compile_program(gl_ctx, vert, frag)
    errors = info.value.errors
    assert errors, info.value.raw_log
    assert {(os.path.basename(f), line) for f, line, _ in errors} == {("lighting.glsl", expected)}, errors
    assert len(errors) == len({(f, line, m) for f, line, m in errors})  # each message once
    assert f"{path}:{expected}: " in str(info.value)


def test_a_link_error_in_an_included_file_names_it(gl_ctx, shader_copy):
    path = shader_copy / "lighting.glsl"
    text = path.read_text()
    path.write_text(
        text.replace(
            "float lambert(vec3 n, vec3 l) {\n" + LIGHTING_BODY,
            "float never_defined(vec3 x);\nfloat lambert(vec3 n, vec3 l) {\n"
            "    return never_defined(n) * max(dot(n, l), 0.0);",
            1,
        )
    )
    expected = path.read_text().splitlines().index("float never_defined(vec3 x);") + 1
    vert, frag = program_sources(Features(), "mesh", str(shader_copy))
    with pytest.raises(ShaderError) as info:
        compile_program(gl_ctx, vert, frag)
    assert info.value.stage == "link"
    assert {(os.path.basename(f), line) for f, line, _ in info.value.errors} == {("lighting.glsl", expected)}


def test_source_line_takes_the_file_from_the_line_number():
    assert source_line(0, 100085) == (1, 85)  # Mesa's string 0 for an included file
    assert source_line(1, 200003) == (2, 3)
    assert source_line(1, 42) == (1, 42)  # a driver that numbers lines itself
