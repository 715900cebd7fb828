#version 330 core
// Mesh fragment stage: per-fragment Phong / Blinn-Phong lighting in shading coordinates (frame.glsl).
// Output: linear radiance L_e, alpha = 1 (coverage; the background clears to 0).

#include "lighting.glsl"
#include "frame.glsl"

in vec3 v_position;
in vec3 v_normal;
#if SHADING_GOURAUD || UBER_SHADER
in vec3 v_radiance_front;
in vec3 v_radiance_back;
#endif

out vec4 frag_color;
#ifdef DEFERRED_GBUFFER
// The G-buffer pass of deferred shading (viewer/renderer/draw.py): frag_color holds the position
// (the object's shading coordinates) and the object's slot (ka.w), g_normal the normal as lit; deferred.frag lights it.
layout(location = 1) out vec4 g_normal;
#endif

// The triangle's own normal, turned towards the eye: the fallback for a normal that
// interpolates to zero (opposite vertex normals on a thin sheet).
vec3 facing_face_normal(vec3 p, vec3 eye) {
    vec3 face = safe_normalize(cross(dFdx(p), dFdy(p)), vec3(0.0, 0.0, 1.0));
    return dot(face, eye - p) < 0.0 ? -face : face;
}

void main() {
#if SHADING_GOURAUD || UBER_SHADER
    if (ACTIVE_GOURAUD) {
        frag_color = vec4(gl_FrontFacing ? v_radiance_front : v_radiance_back, 1.0);
        return;
    }
#endif
#if !SHADING_GOURAUD
    vec3 n = gl_FrontFacing ? v_normal : -v_normal;   // two-sided lighting
#if RENORMALIZE_NORMAL
    n = safe_normalize(n, facing_face_normal(v_position, shading.eye.xyz));
#endif
#ifdef DEFERRED_GBUFFER
    frag_color = vec4(v_position, ka.w);
    g_normal = vec4(n, 0.0);
#else
    frag_color = vec4(shade_surface(v_position, n), 1.0);
#endif
#endif
}
