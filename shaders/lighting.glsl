// Local illumination: the Phong and Blinn-Phong lighting models.
//
//   L_o = k_a L_a + sum_i F_att(d_i) L_s,i ( k_d max(n.l_i, 0) + S_i )
//   Phong: S_i = k_s max(v.r_i, 0)^shininess,  r_i = 2(n.l_i)n - l_i
//   Blinn: S_i = k_s max(n.h_i, 0)^shininess,  h_i = (l_i + v)/|l_i + v|
//   S_i = 0 wherever n.l_i <= 0
//
// Twin: viewer/reference/lighting.py has every function below with the same
// name, arguments and guards (tests/test_lighting.py keeps them paired).
// The guards are described in docs/lighting.md ("Numerical guards").
//
// Feature defines (viewer/features.py) decide which code exists at all:
//   SPECULAR_MODEL      0 none (no material is shiny), 1 Phong, 2 Blinn
//   LIGHT_ATTENUATION   0 no point light attenuates, 1 some do
//   EYE_ATTENUATION     0 / 1
//   AMBIENT             0 / 1
//   UBER_SHADER         1: every effect compiled in, switched by uniforms
//   PRECISION_HALF      1: n, l, v, p and the specular cosine rounded to binary16 (mediump-like)
//   SPECULAR_POW_SCHLICK 1: Schlick's rational c/(s - s c + c) instead of pow(c, s)
//   TERM_VIEW           one term of L_o drawn alone: 1 ambient, 2 diffuse, 3 specular, 4 one light
//                       (TERM_POINT_LIGHT or TERM_DIRECTIONAL_LIGHT, the other -1); absent: all
// The last two are cheaper approximations, never derived from a scene: `python -m viewer bench`
// measures what they cost in accuracy. Off, they leave the compiled code as it was.

#define SPECULAR_NONE 0
#define SPECULAR_PHONG 1
#define SPECULAR_BLINN 2
// Which specular code exists: the scene's model, or both in the uber shader.
#define PHONG_CODE (UBER_SHADER || SPECULAR_MODEL == SPECULAR_PHONG)
#define BLINN_CODE (UBER_SHADER || SPECULAR_MODEL == SPECULAR_BLINN)
#define ATTENUATION_CODE (UBER_SHADER || LIGHT_ATTENUATION || EYE_ATTENUATION)
#ifndef PRECISION_HALF
#define PRECISION_HALF 0
#endif
#ifndef SPECULAR_POW_SCHLICK
#define SPECULAR_POW_SCHLICK 0
#endif
#define TERM_ALL 0
#define TERM_AMBIENT 1
#define TERM_DIFFUSE 2
#define TERM_SPECULAR 3
#define TERM_LIGHT 4
#ifndef TERM_VIEW
#define TERM_VIEW TERM_ALL
#endif

// Vectors shorter than this have no direction (1e-15 units; float32 squares stay normal).
const float MIN_LENGTH_SQUARED = 1e-30;
// F_att's denominator is kept at or above this, so F_att <= 1e12 (light touching the surface).
const float ATTENUATION_DENOMINATOR_MIN = 1e-12;
// specular_lobe: vectors whose |x|^2 is this close to 1 are unit (a normalised float32 vector
// is off by at most ~3.5e-7); below LOBE_SERIES_LIMIT the cosine comes from k = 1 - cos.
const float UNIT_LENGTH_TOLERANCE = 1e-5;
// Shininess below this counts as 0 (0^0 = 1): GPUs flush float32 subnormals to zero, so a
// shininess of 1e-45 would be 0 on the GPU and not in float64, and 0^s jumps from 0 to 1 there.
const float MIN_SHININESS = 1e-30;
const float LOBE_SERIES_LIMIT = 0.05;

struct Material {
    vec3 ka;
    vec3 kd;
    vec3 ks;
    float shininess;
};

#if PRECISION_HALF
// x rounded to the nearest binary16 value, ties to even: 11 significant bits, spacing 2^-24 below
// 2^-14 (half's subnormals), saturated at +-65504 (so the emulation stays finite).
float to_half(float x) {
    float a = min(abs(x), 65504.0);
    if (a < 6.103515625e-05) {
        a = roundEven(a * 16777216.0) / 16777216.0;
    } else {
        uint bits = floatBitsToUint(a);
        bits += 0x0FFFu + ((bits >> 13) & 1u);     // round the 13 dropped mantissa bits to even
        a = uintBitsToFloat(bits & 0xFFFFE000u);
    }
    return x < 0.0 ? -a : a;
}

vec3 to_half(vec3 x) {
    return vec3(to_half(x.x), to_half(x.y), to_half(x.z));
}

#endif
// x/|x|, or fallback where |x| is (numerically) zero.
vec3 safe_normalize(vec3 x, vec3 fallback) {
    float length_squared = dot(x, x);
    return length_squared > MIN_LENGTH_SQUARED ? x * inversesqrt(length_squared) : fallback;
}

// Lambert's cosine: max(n.l, 0).
float lambert(vec3 n, vec3 l) {
    return max(dot(n, l), 0.0);
}

#if PHONG_CODE
// Mirror direction of l about n: r = 2(n.l)n - l.
vec3 reflect_light(vec3 n, vec3 l) {
    return 2.0 * dot(n, l) * n - l;
}

#endif
#if BLINN_CODE
// h = (l + v)/|l + v|; where l = -v, h is undefined and n is used (S is 0 there anyway).
vec3 half_vector(vec3 l, vec3 v, vec3 n) {
    return safe_normalize(l + v, n);
}

#endif
#if PHONG_CODE || BLINN_CODE
// max(c, 0)^shininess, with 0^0 = 1 and c clamped to 1 (rounding can push a cosine past 1,
// which pow(c, 1e6) would blow up).
float specular_power(float c, float shininess) {
    if (shininess < MIN_SHININESS) {
        return 1.0;
    }
    c = min(c, 1.0);
#if PRECISION_HALF
    c = to_half(c);            // a mediump dot product: near 1, steps of 2^-11 that pow amplifies
#endif
#if SPECULAR_POW_SCHLICK
    // Schlick's rational approximation of c^s: exact at c = 0 and 1, no pow (no exp2/log2).
    return c > 0.0 ? c / (shininess - shininess * c + c) : 0.0;
#else
    return c > 0.0 ? pow(c, shininess) : 0.0;
#endif
}

// max(a.b, 0)^shininess. Near the peak, for unit a and b, from k = 1 - a.b = |a - b|^2/2:
// float32 holds k to full relative precision where a.b itself is only good to ~1e-7, an error
// that pow(c, shininess) multiplies by shininess (0.2 at 10^6). There
// c^shininess = exp(shininess ln(1 - k)), ln(1 - k) = -k(1 + k/2 + k^2/3 + k^3/4 + k^4/5) (k < 0.05).
float specular_lobe(vec3 a, vec3 b, float shininess) {
    float c = dot(a, b);
#if SPECULAR_POW_SCHLICK || PRECISION_HALF
    return specular_power(c, shininess);  // the cheap variants model the plain pow path
#else
    vec3 d = a - b;
    float k = 0.5 * dot(d, d);
    bool unit = abs(dot(a, a) - 1.0) <= UNIT_LENGTH_TOLERANCE && abs(dot(b, b) - 1.0) <= UNIT_LENGTH_TOLERANCE;
    if (!unit || k >= LOBE_SERIES_LIMIT || shininess < MIN_SHININESS) {
        return specular_power(c, shininess);
    }
    float log_cosine = -k * (1.0 + k * (0.5 + k * (1.0 / 3.0 + k * (0.25 + k * 0.2))));
    return exp(shininess * log_cosine);
#endif
}

#endif
#if PHONG_CODE
// Phong: max(v.r, 0)^shininess, 0 where n.l <= 0 (v.r can be positive behind the surface).
float phong_specular(vec3 n, vec3 l, vec3 v, float shininess) {
    if (dot(n, l) <= 0.0) {
        return 0.0;
    }
    vec3 r = reflect_light(n, l);
    return specular_lobe(v, r, shininess);
}

#endif
#if BLINN_CODE
// Blinn: max(n.h, 0)^shininess, 0 where n.l <= 0.
float blinn_specular(vec3 n, vec3 l, vec3 v, float shininess) {
    if (dot(n, l) <= 0.0) {
        return 0.0;
    }
    vec3 h = half_vector(l, v, n);
    return specular_lobe(n, h, shininess);
}

#endif
#if ATTENUATION_CODE
// F_att(d) = 1/(F0 + F1 d + F2 d^2); physical 1/d^2 is F = (0, 0, 1), none is F = (1, 0, 0).
float distance_attenuation(float d, vec3 F) {
    return 1.0 / max(F.x + F.y * d + F.z * d * d, ATTENUATION_DENOMINATOR_MIN);
}

#endif

// One light's reflected radiance before attenuation: L_s (k_d max(n.l, 0) + S), where
// light_radiance is the light's L_s (its colour times intensity).
vec3 light_contribution(vec3 n, vec3 l, vec3 v, vec3 light_radiance, Material material, int specular_model) {
#if PRECISION_HALF
    n = to_half(n);            // mediump-like inputs (p is rounded in shade_surface)
    l = to_half(l);
    v = to_half(v);
#endif
    vec3 diffuse = material.kd * lambert(n, l);
#if TERM_VIEW == TERM_DIFFUSE
    return light_radiance * diffuse;
#endif
#if PHONG_CODE && BLINN_CODE
    vec3 specular = material.ks * (specular_model == SPECULAR_PHONG ? phong_specular(n, l, v, material.shininess)
                                                                    : blinn_specular(n, l, v, material.shininess));
#elif PHONG_CODE
    vec3 specular = material.ks * phong_specular(n, l, v, material.shininess);
#elif BLINN_CODE
    vec3 specular = material.ks * blinn_specular(n, l, v, material.shininess);
#else
    vec3 specular = vec3(0.0);  // no material is shiny
#endif
#if TERM_VIEW == TERM_SPECULAR
    return light_radiance * specular;
#endif
    return light_radiance * (diffuse + specular);
}

// Point light at position (p's coordinates: frame.glsl's shading coordinates): l = (position - p)/d, d = |position - p|.
// Where d = 0 the light sits on the surface; l = n (head-on) is used.
vec3 shade_point_light(vec3 p, vec3 n, vec3 v, vec3 position, vec3 light_radiance, vec3 F,
                       Material material, int specular_model) {
    vec3 to_light = position - p;
    vec3 l = safe_normalize(to_light, n);
    vec3 reflected = light_contribution(n, l, v, light_radiance, material, specular_model);
#if LIGHT_ATTENUATION || UBER_SHADER
    reflected *= distance_attenuation(length(to_light), F);
#endif
    return reflected;
}

// Directional light: l = -direction/|direction| (precomputed on the CPU), no attenuation.
vec3 shade_directional_light(vec3 n, vec3 v, vec3 l, vec3 light_radiance, Material material, int specular_model) {
    return light_contribution(n, l, v, light_radiance, material, specular_model);
}
