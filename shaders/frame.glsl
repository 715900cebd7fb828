// Per-frame and per-object uniform blocks (std140); viewer/renderer/uniforms.py states the same
// layout as NumPy dtypes (tests/test_uniform_layout.py checks they agree) and fills them.
// Array sizes are the scene's light counts, so loops have compile-time bounds.

struct PointLight {
    vec4 position;     // view space (w unused)
    vec4 radiance;     // L_s = colour * intensity
    vec4 attenuation;  // F0, F1, F2 of F_att
};

struct DirectionalLight {
    vec4 to_light;     // l = -direction/|direction|, view space
    vec4 radiance;
};

layout(std140) uniform Frame {
    mat4 projection;
    vec4 ambient;          // L_a
    vec4 eye_attenuation;  // F0, F1, F2 of F_eye
    ivec4 switches;        // uber shader only: point lights, directional lights, specular model, Gouraud
#if NUM_POINT_LIGHTS > 0
    PointLight point_lights[NUM_POINT_LIGHTS];
#endif
#if NUM_DIRECTIONAL_LIGHTS > 0
    DirectionalLight directional_lights[NUM_DIRECTIONAL_LIGHTS];
#endif
};

layout(std140) uniform Object {
    mat4 model_view;
    mat4 normal_matrix;    // inverse transpose of model_view's 3x3, in the upper left
    vec4 ka;
    vec4 kd;
    vec4 ks;               // w = shininess
};

#if UBER_SHADER
#define ACTIVE_POINT_LIGHTS switches.x
#define ACTIVE_DIRECTIONAL_LIGHTS switches.y
#define ACTIVE_SPECULAR_MODEL switches.z
#define ACTIVE_GOURAUD (switches.w != 0)
#else
#define ACTIVE_POINT_LIGHTS NUM_POINT_LIGHTS
#define ACTIVE_DIRECTIONAL_LIGHTS NUM_DIRECTIONAL_LIGHTS
#define ACTIVE_SPECULAR_MODEL SPECULAR_MODEL
#define ACTIVE_GOURAUD (SHADING_GOURAUD != 0)
#endif

Material object_material() {
    return Material(ka.rgb, kd.rgb, ks.rgb, ks.w);
}

// L_e = F_eye(|p|) (k_a L_a + sum over lights), p and n in view space (the eye at the origin).
vec3 shade_surface_material(vec3 p, vec3 n, Material material) {
#if PRECISION_HALF
    p = to_half(p);            // mediump-like position (n, l, v: in light_contribution)
#endif
    vec3 v = safe_normalize(-p, n);
    vec3 radiance = vec3(0.0);
#if AMBIENT || UBER_SHADER
    radiance += material.ka * ambient.rgb;                                   // ambient
#endif
#if NUM_POINT_LIGHTS > 0
    for (int i = 0; i < ACTIVE_POINT_LIGHTS; ++i) {                          // diffuse + specular
        radiance += shade_point_light(p, n, v, point_lights[i].position.xyz, point_lights[i].radiance.rgb,
                                      point_lights[i].attenuation.xyz, material, ACTIVE_SPECULAR_MODEL);
    }
#endif
#if NUM_DIRECTIONAL_LIGHTS > 0
    for (int i = 0; i < ACTIVE_DIRECTIONAL_LIGHTS; ++i) {
        radiance += shade_directional_light(n, v, directional_lights[i].to_light.xyz,
                                            directional_lights[i].radiance.rgb, material, ACTIVE_SPECULAR_MODEL);
    }
#endif
#if EYE_ATTENUATION || UBER_SHADER
    radiance *= distance_attenuation(length(p), eye_attenuation.xyz);       // eye attenuation
#endif
    return radiance;
}

// The same, with the drawn object's material (the Object block).
vec3 shade_surface(vec3 p, vec3 n) {
    return shade_surface_material(p, n, object_material());
}
