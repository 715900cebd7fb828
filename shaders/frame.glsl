// Per-frame and per-object uniform blocks (std140); viewer/renderer/uniforms.py states the same
// layout as NumPy dtypes (tests/test_uniform_layout.py checks they agree) and fills them.
// Array sizes are the scene's light counts, so loops have compile-time bounds.
//
// Lighting is computed in shading coordinates: the view's axes, with the origin at the centre of
// the object being drawn. Everything lit is then within the object's size of the origin, so
// float32 keeps positions and l = light - p exact however far the eye is; the eye and the point
// lights are placed in these coordinates in float64 on the CPU, per object.

struct PointLight {
    vec4 radiance;     // L_s = colour * intensity
    vec4 attenuation;  // F0, F1, F2 of F_att
};

struct DirectionalLight {
    vec4 to_light;     // l = -direction/|direction|, view (and shading) axes
    vec4 radiance;
};

// The eye and the point lights in one object's shading coordinates.
struct ShadingFrame {
    vec4 eye;
#if NUM_POINT_LIGHTS > 0
    vec4 point_positions[NUM_POINT_LIGHTS];
#endif
};

layout(std140) uniform Frame {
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
    mat4 model_view_projection;  // clip coordinates from mesh coordinates, composed in float64
    mat4 model_to_shading;       // shading coordinates from mesh coordinates
    mat4 normal_matrix;          // inverse transpose of model_to_shading's 3x3, in the upper left
    vec4 ka;
    vec4 kd;
    vec4 ks;                     // w = shininess
    ShadingFrame shading;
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
// The lights the loops run over: all, none (ambient term view) or one (light term view).
#if TERM_VIEW == TERM_LIGHT
#define FIRST_POINT_LIGHT max(TERM_POINT_LIGHT, 0)
#define END_POINT_LIGHT (TERM_POINT_LIGHT + 1)
#define FIRST_DIRECTIONAL_LIGHT max(TERM_DIRECTIONAL_LIGHT, 0)
#define END_DIRECTIONAL_LIGHT (TERM_DIRECTIONAL_LIGHT + 1)
#elif TERM_VIEW == TERM_AMBIENT
#define FIRST_POINT_LIGHT 0
#define END_POINT_LIGHT 0
#define FIRST_DIRECTIONAL_LIGHT 0
#define END_DIRECTIONAL_LIGHT 0
#else
#define FIRST_POINT_LIGHT 0
#define END_POINT_LIGHT ACTIVE_POINT_LIGHTS
#define FIRST_DIRECTIONAL_LIGHT 0
#define END_DIRECTIONAL_LIGHT ACTIVE_DIRECTIONAL_LIGHTS
#endif

Material object_material() {
    return Material(ka.rgb, kd.rgb, ks.rgb, ks.w);
}

// L_e = F_eye(|e - p|) L_o, L_o = k_a L_a + sum over lights; p, n, the eye e and the point lights
// in shading coordinates (``lights``).
vec3 shade_surface(vec3 p, vec3 n, Material material, ShadingFrame lights) {
#if PRECISION_HALF
    p = to_half(p);            // mediump-like position (n, l, v: in light_contribution)
#endif
    vec3 to_eye = lights.eye.xyz - p;
    vec3 v = safe_normalize(to_eye, n);
    vec3 outgoing = vec3(0.0);                                               // L_o, then L_e
#if (AMBIENT || UBER_SHADER) && (TERM_VIEW == TERM_ALL || TERM_VIEW == TERM_AMBIENT)
    outgoing += material.ka * ambient.rgb;                                   // ambient
#endif
#if NUM_POINT_LIGHTS > 0
    for (int i = FIRST_POINT_LIGHT; i < END_POINT_LIGHT; ++i) {                          // diffuse + specular
        outgoing += shade_point_light(p, n, v, lights.point_positions[i].xyz, point_lights[i].radiance.rgb,
                                      point_lights[i].attenuation.xyz, material, ACTIVE_SPECULAR_MODEL);
    }
#endif
#if NUM_DIRECTIONAL_LIGHTS > 0
    for (int i = FIRST_DIRECTIONAL_LIGHT; i < END_DIRECTIONAL_LIGHT; ++i) {
        outgoing += shade_directional_light(n, v, directional_lights[i].to_light.xyz,
                                            directional_lights[i].radiance.rgb, material, ACTIVE_SPECULAR_MODEL);
    }
#endif
#if EYE_ATTENUATION || UBER_SHADER
    outgoing *= distance_attenuation(length(to_eye), eye_attenuation.xyz);  // eye attenuation
#endif
    return outgoing;
}

// The same, with the drawn object's material and shading coordinates (the Object block).
vec3 shade_surface(vec3 p, vec3 n) {
    return shade_surface(p, n, object_material(), shading);
}
