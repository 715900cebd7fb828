#version 330 core
// Deferred shading, lighting pass: each covered pixel lit once, from what the G-buffer pass
// (mesh.frag with DEFERRED_GBUFFER) stored: view-space position, the object's slot, and the
// normal exactly as the forward pass would light it. Background pixels never get here (the
// depth test keeps covered pixels only) and stay as cleared: background colour, alpha 0.

#include "lighting.glsl"
#include "frame.glsl"

uniform sampler2D g_position_map;   // xyz: view-space p, w: object slot
uniform sampler2D g_normal_map;     // xyz: n, renormalised and turned for two-sided lighting

// Every object's material, by slot (viewer/renderer/uniforms.py: MATERIALS, which also sets
// DEFERRED_MAX_OBJECTS).
struct ObjectMaterial {
    vec4 ka;
    vec4 kd;
    vec4 ks;           // w = shininess
};

layout(std140) uniform Materials {
    ObjectMaterial materials[DEFERRED_MAX_OBJECTS];
};

out vec4 frag_color;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 surface = texelFetch(g_position_map, texel, 0);
    ObjectMaterial m = materials[int(surface.w)];
    Material material = Material(m.ka.rgb, m.kd.rgb, m.ks.rgb, m.ks.w);
    frag_color = vec4(shade_surface_material(surface.xyz, texelFetch(g_normal_map, texel, 0).xyz, material), 1.0);
}
