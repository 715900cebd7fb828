#version 330 core
// Deferred shading, lighting pass: each covered pixel lit once, from what the G-buffer pass
// (mesh.frag with DEFERRED_GBUFFER) stored: the position in its object's shading coordinates
// (frame.glsl), the object's slot, and the normal exactly as the forward pass would light it.
// Background pixels never get here (the depth test keeps covered pixels only) and stay as
// cleared: background colour, alpha 0.

#include "lighting.glsl"
#include "frame.glsl"

uniform sampler2D g_position_map;   // xyz: p in its object's shading coordinates, w: object slot
uniform sampler2D g_normal_map;     // xyz: n, renormalised and turned for two-sided lighting

// Every object's material and shading frame, by slot (viewer/renderer/uniforms.py:
// materials_dtype, which also sets DEFERRED_MAX_OBJECTS).
struct ObjectMaterial {
    vec4 ka;
    vec4 kd;
    vec4 ks;           // w = shininess
};

layout(std140) uniform Materials {
    ObjectMaterial materials[DEFERRED_MAX_OBJECTS];
    ShadingFrame shading_frames[DEFERRED_MAX_OBJECTS];
};

out vec4 frag_color;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 surface = texelFetch(g_position_map, texel, 0);
    int slot = int(surface.w);
    ObjectMaterial m = materials[slot];
    Material material = Material(m.ka.rgb, m.kd.rgb, m.ks.rgb, m.ks.w);
    frag_color = vec4(shade_surface(surface.xyz, texelFetch(g_normal_map, texel, 0).xyz, material,
                                    shading_frames[slot]), 1.0);
}
