"""Evaluate the functions of shaders/lighting.glsl on the GPU over many inputs in one draw.

Inputs go in as RGBA32F textures (one texel per case), outputs come back from four
RGBA32F colour attachments, so thousands of cases cost one draw call.
"""

from __future__ import annotations

import os

import numpy as np

from viewer import resources
from viewer.shaders import ShaderSource, compile_program

HARNESS_FRAG = """#version 330 core
#include "lighting.glsl"
uniform sampler2D in_n;   // n.xyz, shininess
uniform sampler2D in_l;   // l.xyz, d
uniform sampler2D in_v;   // v.xyz, c
uniform sampler2D in_F;   // F.xyz, specular model
layout(location = 0) out vec4 out_scalars;   // lambert, phong, blinn, specular_power(c, s)
layout(location = 1) out vec4 out_attenuation;  // distance_attenuation(d, F), |r|, n.h, 0
layout(location = 2) out vec4 out_normalize;    // safe_normalize(n, l)
layout(location = 3) out vec4 out_contribution; // light_contribution(n, l, v, 1, material, model)
void main() {
    ivec2 ij = ivec2(gl_FragCoord.xy);
    vec4 N = texelFetch(in_n, ij, 0), Lt = texelFetch(in_l, ij, 0);
    vec4 V = texelFetch(in_v, ij, 0), F = texelFetch(in_F, ij, 0);
    vec3 n = N.xyz, l = Lt.xyz, v = V.xyz;
    float shininess = N.w;
    out_scalars = vec4(lambert(n, l), phong_specular(n, l, v, shininess), blinn_specular(n, l, v, shininess),
                       specular_power(V.w, shininess));
    out_attenuation = vec4(distance_attenuation(Lt.w, F.xyz), length(reflect_light(n, l)),
                           dot(n, half_vector(l, v, n)), 0.0);
    out_normalize = vec4(safe_normalize(n, l), 0.0);
    Material material = Material(vec3(0.25), vec3(0.5, 0.6, 0.7), vec3(0.9, 0.8, 0.7), shininess);
    out_contribution = vec4(light_contribution(n, l, v, vec3(1.0), material, int(F.w)), 0.0);
}
"""
HARNESS_VERT = """#version 330 core
in vec2 in_vert;
void main() { gl_Position = vec4(in_vert, 0.0, 1.0); }
"""
DEFINES = {"UBER_SHADER": "1", "SPECULAR_MODEL": "2", "LIGHT_ATTENUATION": "1", "EYE_ATTENUATION": "1"}


class GlslTwin:
    """Compiles the harness once; :meth:`evaluate` runs N cases."""

    def __init__(self, ctx, tmp_dir: str, width: int = 64):
        self.ctx, self.width = ctx, width
        shader_dir = resources.shader_dir()
        paths = {}
        for name, text in (("twin.frag", HARNESS_FRAG), ("twin.vert", HARNESS_VERT)):
            paths[name] = os.path.join(tmp_dir, name)
            with open(paths[name], "w") as fh:
                fh.write(text)
        frag = ShaderSource(paths["twin.frag"], DEFINES, [shader_dir])
        vert = ShaderSource(paths["twin.vert"], {}, [])
        self.program = compile_program(ctx, vert, frag)
        quad = np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4")
        self.vbo = ctx.buffer(quad.tobytes())
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "2f", "in_vert")])

    def evaluate(self, n, l, v, shininess, d, c, F, specular_model) -> dict[str, np.ndarray]:
        count = len(n)
        w = self.width
        h = -(-count // w)

        def pack(xyz, wcol):
            a = np.zeros((h * w, 4), dtype="f4")
            a[:count, :3] = xyz
            a[:count, 3] = wcol
            return a

        ctx = self.ctx
        inputs = [pack(n, shininess), pack(l, d), pack(v, c), pack(F, specular_model)]
        textures = []
        for unit, (name, data) in enumerate(zip(("in_n", "in_l", "in_v", "in_F"), inputs)):
            tex = ctx.texture((w, h), 4, data.tobytes(), dtype="f4")
            tex.filter = (ctx.NEAREST, ctx.NEAREST)
            tex.use(unit)
            self.program[name].value = unit
            textures.append(tex)
        outputs = [ctx.texture((w, h), 4, dtype="f4") for _ in range(4)]
        fbo = ctx.framebuffer(outputs)
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        ctx.disable(ctx.DEPTH_TEST)
        self.vao.render(ctx.TRIANGLE_STRIP)
        result = [np.frombuffer(t.read(), dtype="f4").reshape(-1, 4)[:count].astype(np.float64) for t in outputs]
        for obj in textures + outputs + [fbo]:
            obj.release()
        # moderngl still tracks the released framebuffer as bound; the next Framebuffer.use()
        # elsewhere would then raise GL_INVALID_OPERATION. Rebind what GL now has bound (0).
        ctx.detect_framebuffer().use()
        s, a, nz, ct = result
        return {"lambert": s[:, 0], "phong_specular": s[:, 1], "blinn_specular": s[:, 2],
                "specular_power": s[:, 3], "distance_attenuation": a[:, 0], "reflect_length": a[:, 1],
                "n_dot_h": a[:, 2], "safe_normalize": nz[:, :3], "light_contribution": ct[:, :3]}

    def release(self):
        self.vao.release()
        self.vbo.release()
        self.program.release()


def numpy_twin(n, l, v, shininess, d, c, F, specular_model) -> dict[str, np.ndarray]:
    """The same quantities from viewer.reference.lighting in float64."""
    from viewer.reference import lighting as L

    material = L.Material(np.full(3, 0.25), np.array([0.5, 0.6, 0.7]), np.array([0.9, 0.8, 0.7]),
                          np.asarray(shininess, float))
    contribution = np.stack([L.light_contribution(n[i], l[i], v[i], np.ones(3),
                                                  L.Material(material.ka, material.kd, material.ks, shininess[i]),
                                                  int(specular_model[i])) for i in range(len(n))])
    return {"lambert": L.lambert(n, l), "phong_specular": L.phong_specular(n, l, v, shininess),
            "blinn_specular": L.blinn_specular(n, l, v, shininess), "specular_power": L.specular_power(c, shininess),
            "distance_attenuation": L.distance_attenuation(d, F),
            "reflect_length": np.linalg.norm(L.reflect_light(n, l), axis=-1),
            "n_dot_h": L.dot(n, L.half_vector(l, v, n)), "safe_normalize": L.safe_normalize(n, l),
            "light_contribution": contribution}
