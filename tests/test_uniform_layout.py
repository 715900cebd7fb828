"""The std140 blocks as viewer/renderer/uniforms.py states them (NumPy structured dtypes) against
what the driver reports for the compiled programs: block sizes, every member's name, offset, GL
type, array length and strides, for every program (mesh, flat, gbuffer, deferred) in specialised
and uber variants. The driver is asked through GL program introspection (glGetActiveUniformsiv),
which moderngl does not expose for block members."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from viewer.features import Features
from viewer.renderer.programs import PROGRAMS, ProgramCache
from viewer.renderer.uniforms import frame_dtype, materials_dtype, object_dtype
from viewer.scene import MAX_LIGHTS

GL_ACTIVE_UNIFORMS = 0x8B86
GL_UNIFORM_TYPE, GL_UNIFORM_SIZE, GL_UNIFORM_BLOCK_INDEX = 0x8A37, 0x8A38, 0x8A3A
GL_UNIFORM_OFFSET, GL_UNIFORM_ARRAY_STRIDE, GL_UNIFORM_MATRIX_STRIDE = 0x8A3B, 0x8A3C, 0x8A3D
GL_UNIFORM_BLOCK_DATA_SIZE = 0x8A40
GL_INVALID_INDEX = 0xFFFFFFFF
GL_FLOAT_VEC4, GL_INT_VEC4, GL_FLOAT_MAT4 = 0x8B52, 0x8B55, 0x8B5C

VARIANTS = {
    "one_point": Features(),
    "no_lights": Features(point_lights=0, directional_lights=0, specular="none"),
    "directional_only": Features(point_lights=0, directional_lights=2, specular="phong"),
    "mixed_gouraud": Features(
        point_lights=3, directional_lights=1, shading="vertex", light_attenuation=True, eye_attenuation=True
    ),
    "approximations": Features(point_lights=2, precision="half", specular_power="schlick"),
    "uber": Features(uber=True),
}


class _Introspection:
    """glGetActiveUniformsiv and friends through the current context's GetProcAddress."""

    def __init__(self):
        egl = ctypes.CDLL("libEGL.so.1")
        egl.eglGetProcAddress.restype, egl.eglGetProcAddress.argtypes = ctypes.c_void_p, [ctypes.c_char_p]

        def fn(name, *argtypes, restype=None):
            address = egl.eglGetProcAddress(name.encode())
            assert address, f"{name} not found"
            return ctypes.CFUNCTYPE(restype, *argtypes)(address)

        u, i, p = ctypes.c_uint, ctypes.c_int, ctypes.POINTER
        self.program_iv = fn("glGetProgramiv", u, u, p(i))
        self.uniform_name = fn("glGetActiveUniformName", u, u, i, p(i), ctypes.c_char_p)
        self.uniforms_iv = fn("glGetActiveUniformsiv", u, i, p(u), u, p(i))
        self.block_index = fn("glGetUniformBlockIndex", u, ctypes.c_char_p, restype=u)
        self.block_iv = fn("glGetActiveUniformBlockiv", u, u, u, p(i))

    def block(self, program: int, name: str):
        """(data size, {member: (offset, type, array length, array stride, matrix stride)}) or None."""
        index = self.block_index(program, name.encode())
        if index == GL_INVALID_INDEX:
            return None
        size = ctypes.c_int(0)
        self.block_iv(program, index, GL_UNIFORM_BLOCK_DATA_SIZE, ctypes.byref(size))
        count = ctypes.c_int(0)
        self.program_iv(program, GL_ACTIVE_UNIFORMS, ctypes.byref(count))
        indices = (ctypes.c_uint * count.value)(*range(count.value))

        def query(pname):
            out = (ctypes.c_int * count.value)()
            self.uniforms_iv(program, count.value, indices, pname, out)
            return list(out)

        blocks, offsets, types, sizes = (
            query(x) for x in (GL_UNIFORM_BLOCK_INDEX, GL_UNIFORM_OFFSET, GL_UNIFORM_TYPE, GL_UNIFORM_SIZE)
        )
        array_strides, matrix_strides = query(GL_UNIFORM_ARRAY_STRIDE), query(GL_UNIFORM_MATRIX_STRIDE)
        members = {}
        for k in range(count.value):
            if blocks[k] != index:
                continue
            buffer = ctypes.create_string_buffer(256)
            self.uniform_name(program, k, len(buffer), None, buffer)
            members[buffer.value.decode()] = (offsets[k], types[k], sizes[k], array_strides[k], matrix_strides[k])
        return size.value, members


def expected_members(dtype: np.dtype, prefix: str = "", base: int = 0) -> dict:
    """The GL names and properties of ``dtype``'s members, by the std140 rules GL reports them:
    an array of structs as one entry per element's member, an array of vec4 as ``name[0]``."""
    members = {}
    for name in dtype.names:
        field, offset = dtype.fields[name][:2]
        sub, shape = field.base, field.shape
        if sub.names is not None:
            for i in range(shape[0] if shape else 1):
                element = f"{prefix}{name}[{i}]." if shape else f"{prefix}{name}."
                members.update(expected_members(sub, element, base + offset + i * sub.itemsize))
            continue
        gl_type = {("f", (4,)): GL_FLOAT_VEC4, ("i", (4,)): GL_INT_VEC4, ("f", (4, 4)): GL_FLOAT_MAT4}
        if shape in ((4,), (4, 4)):
            members[prefix + name] = (base + offset, gl_type[sub.kind, shape], 1, 0, 16 if shape == (4, 4) else 0)
        else:
            assert shape[1:] == (4,), f"{name}: only vec4, ivec4, mat4 and arrays of them are std140-packed here"
            members[f"{prefix}{name}[0]"] = (base + offset, gl_type[sub.kind, (4,)], shape[0], 16, 0)
    return members


@pytest.fixture(scope="module")
def introspection(gl_ctx):
    with gl_ctx:
        return _Introspection()


def test_expected_members_flattens_structs_and_arrays():
    """The flattening the layout test relies on, on a dtype whose GL names are known."""
    members = expected_members(frame_dtype(2, 0))
    assert members["switches"] == (32, GL_INT_VEC4, 1, 0, 0)
    assert members["point_lights[1].attenuation"] == (48 + 32 + 16, GL_FLOAT_VEC4, 1, 0, 0)
    assert "directional_lights[0].to_light" not in members
    members = expected_members(object_dtype(3))
    assert members["model_to_shading"] == (64, GL_FLOAT_MAT4, 1, 0, 16)
    assert members["shading.eye"] == (240, GL_FLOAT_VEC4, 1, 0, 0)
    assert members["shading.point_positions[0]"] == (256, GL_FLOAT_VEC4, 3, 16, 0)


# Every (program, variant) the renderer can build; the uber shader is never shaded deferred
# (Renderer.deferrable), and its Materials block (64 objects x 64 lights) would not link.
PROGRAM_VARIANTS = [
    (program, variant)
    for program in sorted(PROGRAMS)
    for variant in sorted(VARIANTS)
    if (program, variant) != ("deferred", "uber")
]


@pytest.mark.parametrize("program, variant", PROGRAM_VARIANTS)
def test_block_dtypes_match_the_driver(gl_ctx, introspection, program, variant):
    features = VARIANTS[variant]
    compiled = ProgramCache(gl_ctx).get(features, program)
    n_point = MAX_LIGHTS if features.uber else features.point_lights
    n_directional = MAX_LIGHTS if features.uber else features.directional_lights
    blocks = {
        "Frame": frame_dtype(n_point, n_directional),
        "Object": object_dtype(n_point),
        "Materials": materials_dtype(n_point),
    }
    required = {"deferred": {"Frame", "Materials"}}.get(program, {"Frame", "Object"})
    checked = set()
    for name, dtype in blocks.items():
        reported = introspection.block(compiled.glo, name)
        if reported is None:
            assert name not in required, f"{program}: block {name} missing"
            continue
        size, members = reported
        assert size == dtype.itemsize, f"{name}: driver {size} bytes, dtype {dtype.itemsize}"
        assert size == compiled[name].size  # moderngl's own view of the block agrees
        assert members == expected_members(dtype), f"{name} members differ"
        checked.add(name)
    assert checked >= required
