#version 330 core
// Deferred shading, lighting pass: each covered pixel lit once, from what the G-buffer pass
// (mesh.frag with DEFERRED_GBUFFER) stored: view-space position, the object's slot, and the
// normal exactly as the forward pass would light it. Background pixels never get here (the
// depth test keeps covered pixels only) and stay as cleared: background colour, alpha 0.

#include "lighting.glsl"
#include "frame.glsl"

uniform sampler2D g_position_map;   // xyz: view-space p, w: object slot
uniform sampler2D g_normal_map;     // xyz: n, renormalised and turned for two-sided lighting

// Per object k_a, k_d, (k_s, shininess): rows 3 i, 3 i + 1, 3 i + 2 (viewer/renderer.py).
layout(std140) uniform Materials {
    vec4 material_rows[3 * 64];
};

out vec4 frag_color;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 surface = texelFetch(g_position_map, texel, 0);
    int row = 3 * int(surface.w);
    Material material = Material(material_rows[row].rgb, material_rows[row + 1].rgb, material_rows[row + 2].rgb,
                                 material_rows[row + 2].w);
    frag_color = vec4(shade_surface(surface.xyz, texelFetch(g_normal_map, texel, 0).xyz, material), 1.0);
}
