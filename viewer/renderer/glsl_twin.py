"""Evaluate the functions of shaders/lighting.glsl on the GPU over many inputs in one draw.

Inputs go in as RGBA32F textures (one texel per case), outputs come back from four
RGBA32F colour attachments, so thousands of cases cost one draw call.
"""

from __future__ import annotations

import os

import numpy as np

from viewer import resources
from viewer.renderer.glsl import ShaderSource, compile_program

HARNESS_FRAG = """#version 330 core
#include "lighting.glsl"
uniform sampler2D in_n;   // n.xyz, shininess
uniform sampler2D in_l;   // l.xyz, d
uniform sampler2D in_v;   // v.xyz, c
uniform sampler2D in_F;   // F.xyz, specular model
layout(location = 0) out vec4 out_scalars;   // lambert, phong, blinn, specular_power(c, s)
layout(location = 1) out vec4 out_attenuation;  // distance_attenuation(d, F), |r|, n.h, specular_lobe(n, v, s)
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
                           dot(n, half_vector(l, v, n)), specular_lobe(n, v, shininess));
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
        return {
            "lambert": s[:, 0],
            "phong_specular": s[:, 1],
            "blinn_specular": s[:, 2],
            "specular_power": s[:, 3],
            "distance_attenuation": a[:, 0],
            "reflect_length": a[:, 1],
            "n_dot_h": a[:, 2],
            "specular_lobe": a[:, 3],
            "safe_normalize": nz[:, :3],
            "light_contribution": ct[:, :3],
        }

    def release(self):
        self.vao.release()
        self.vbo.release()
        self.program.release()


def numpy_twin(n, l, v, shininess, d, c, F, specular_model) -> dict[str, np.ndarray]:
    """The same quantities from viewer.reference.lighting in float64."""
    from viewer.reference import lighting as L

    material = L.Material(
        np.full(3, 0.25), np.array([0.5, 0.6, 0.7]), np.array([0.9, 0.8, 0.7]), np.asarray(shininess, float)
    )
    # Both models over all cases at once, then each case's own (same values as case by case).
    contribution = np.where(
        (np.asarray(specular_model) == L.SPECULAR_PHONG)[:, None],
        L.light_contribution(n, l, v, np.ones(3), material, L.SPECULAR_PHONG),
        L.light_contribution(n, l, v, np.ones(3), material, L.SPECULAR_BLINN),
    )
    return {
        "lambert": L.lambert(n, l),
        "phong_specular": L.phong_specular(n, l, v, shininess),
        "blinn_specular": L.blinn_specular(n, l, v, shininess),
        "specular_power": L.specular_power(c, shininess),
        "distance_attenuation": L.distance_attenuation(d, F),
        "reflect_length": np.linalg.norm(L.reflect_light(n, l), axis=-1),
        "n_dot_h": L.dot(n, L.half_vector(l, v, n)),
        "specular_lobe": L.specular_lobe(n, v, shininess),
        "safe_normalize": L.safe_normalize(n, l),
        "light_contribution": contribution,
    }


# -- adversarial inputs (tests/test_stability_lighting.py) ----------------------------------------

FAMILIES = ("random", "grazing_light", "grazing_view", "opposite", "behind", "peak", "distance", "non_unit")


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _tangent(n, rng):
    return _unit(np.cross(n, rng.normal(size=n.shape)))


def adversarial_batch(family: str, rng, count: int, shininess) -> tuple:
    """(n, l, v, shininess, d, c, F, specular_model) arrays for ``count`` cases of one family,
    rounded to float32 (so both twins see the same inputs), as float64.

    grazing_*: n.l or n.v = +-10^U(-9, -1); opposite: v = -l (+ 10^U(-9, -1) noise, or none);
    behind: n.l < 0 with v on the mirror direction (Phong's v.r > 0 there); peak: v and h within
    10^U(-4, 1)/sqrt(shininess) rad of r and n; distance: d = 10^U(-9, 6) with F0 = 0 among the
    F's; non_unit: n, l, v of lengths 10^U(-14, 14), some exactly zero.
    """
    n = _unit(rng.normal(size=(count, 3)))
    l = _unit(rng.normal(size=(count, 3)))
    v = _unit(rng.normal(size=(count, 3)))
    tiny = 10.0 ** rng.uniform(-9, -1, count) * rng.choice([-1.0, 1.0], count)
    if family == "grazing_light":
        l = _unit(_tangent(n, rng) + tiny[:, None] * n)
    elif family == "grazing_view":
        v = _unit(_tangent(n, rng) + tiny[:, None] * n)
        l = _unit(n + rng.normal(scale=0.5, size=(count, 3)))
    elif family == "opposite":
        noise = np.where(rng.random(count) < 0.25, 0.0, np.abs(tiny))[:, None] * rng.normal(size=(count, 3))
        v = _unit(-l + noise)
    elif family == "behind":
        l = _unit(l - (np.sum(n * l, -1)[:, None] + np.abs(tiny)[:, None] + 0.05) * n)
        v = _unit(2.0 * np.sum(n * l, -1)[:, None] * n - l)
    elif family == "peak":
        l = _unit(n + rng.normal(scale=0.4, size=(count, 3)))
        r = 2.0 * np.sum(n * l, -1)[:, None] * n - l
        angle = 10.0 ** rng.uniform(-4, 1, count) / np.sqrt(np.maximum(shininess, 1.0))
        v = _unit(np.cos(angle)[:, None] * r + np.sin(angle)[:, None] * _tangent(r, rng))
    elif family == "non_unit":
        lengths = 10.0 ** rng.uniform(-14, 14, (3, count, 1)) * (rng.random((3, count, 1)) > 0.05)
        n, l, v = n * lengths[0], l * lengths[1], v * lengths[2]
    d = 10.0 ** rng.uniform(-9, 6, count) if family == "distance" else rng.uniform(0.01, 20, count)
    choices = np.array([(1, 0, 0), (0, 0, 1), (0, 1, 0), (0, 0.5, 0.2), (1, 0.09, 0.032)], float)
    F = choices[rng.integers(0, len(choices), count)]
    c = np.where(rng.random(count) < 0.5, 1.0 - 10.0 ** rng.uniform(-8, -1, count), rng.uniform(-1, 1, count))
    model = rng.integers(1, 3, count).astype(float)
    s = np.broadcast_to(np.asarray(shininess, float), (count,))
    return tuple(np.asarray(a, np.float32).astype(np.float64) for a in (n, l, v, s, d, c, F, model))
