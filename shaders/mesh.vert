#version 330 core
// Mesh vertex stage: position and normal in shading coordinates (frame.glsl) for per-fragment
// lighting, or the whole lighting equation per vertex under Gouraud shading.

#include "lighting.glsl"
#include "frame.glsl"
#include "material.glsl"

in vec3 in_position;
in vec3 in_normal;
#if MATERIAL_INPUTS
in vec2 in_uv;          // texture coordinates, v up
in vec3 in_color;       // the vertex colour (linear), a factor of k_d
out vec2 v_uv;
out vec3 v_kd;
#endif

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
#if MATERIAL_INPUTS
    v_uv = in_uv;
    v_kd = in_color;
#endif
#if SHADING_GOURAUD || UBER_SHADER
    if (ACTIVE_GOURAUD) {
        vec3 n = safe_normalize(v_normal, vec3(0.0, 0.0, 1.0));
#if MATERIAL_INPUTS
        // Gouraud with maps: the material too is taken at the vertex (its uv), then the radiance
        // is interpolated, so a map shows only at vertex resolution.
        Material material = surface_material(in_uv, in_color);
        v_radiance_front = shade_surface(p.xyz, n, material, shading);
        v_radiance_back = shade_surface(p.xyz, -n, material, shading);
#else
        v_radiance_front = shade_surface(p.xyz, n);
        v_radiance_back = shade_surface(p.xyz, -n);
#endif
    } else {
        v_radiance_front = vec3(0.0);
        v_radiance_back = vec3(0.0);
    }
#endif
}
