#version 330 core
// Mesh vertex stage: position and normal in shading coordinates (frame.glsl) for per-fragment
// lighting, or the whole lighting equation per vertex under Gouraud shading.

#include "lighting.glsl"
#include "frame.glsl"

in vec3 in_position;
in vec3 in_normal;

out vec3 v_position;   // shading coordinates
out vec3 v_normal;     // shading (= view) axes, not normalised (interpolated, then renormalised)
#if SHADING_GOURAUD || UBER_SHADER
out vec3 v_radiance_front;
out vec3 v_radiance_back;   // two-sided lighting: the back face sees -n
#endif

void main() {
    vec4 p = model_to_shading * vec4(in_position, 1.0);
    v_position = p.xyz;
    v_normal = mat3(normal_matrix) * in_normal;
    gl_Position = model_view_projection * vec4(in_position, 1.0);
#if SHADING_GOURAUD || UBER_SHADER
    if (ACTIVE_GOURAUD) {
        vec3 n = safe_normalize(v_normal, vec3(0.0, 0.0, 1.0));
        v_radiance_front = shade_surface(p.xyz, n);
        v_radiance_back = shade_surface(p.xyz, -n);
    } else {
        v_radiance_front = vec3(0.0);
        v_radiance_back = vec3(0.0);
    }
#endif
}
