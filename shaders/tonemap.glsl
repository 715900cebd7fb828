// Display transform: exposure, a tone-mapping operator, then the sRGB curve.
// Twin: viewer/tonemap.py (same names, operators and constants; tests/test_tonemap.py pairs them).
// The float images (.npy, .exr) stay linear; only what is shown or written as 8-bit goes here.
//
//   exposed = L 2^exposure_stops
//   clamp:    T(x) = min(x, 1)
//   reinhard: T(x) = x / (1 + x)
//   aces:     T(x) = min(x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), 1)   (Narkowicz's fit)
// applied per channel to max(x, 0); NaN counts as 0.

#define TONEMAP_CLAMP 0
#define TONEMAP_REINHARD 1
#define TONEMAP_ACES 2

// Radiance above this is treated as this (x/(1 + x) and the ACES ratio are 1 there to float32
// precision), so +inf maps to white instead of inf/inf.
const float TONEMAP_RADIANCE_MAX = 1e18;

vec3 tone_map(vec3 radiance, float exposure_stops, int operator) {
    vec3 x = vec3(isnan(radiance.r) ? 0.0 : radiance.r, isnan(radiance.g) ? 0.0 : radiance.g,
                  isnan(radiance.b) ? 0.0 : radiance.b);
    x = clamp(x * exp2(exposure_stops), 0.0, TONEMAP_RADIANCE_MAX);
    if (operator == TONEMAP_REINHARD) {
        return x / (1.0 + x);
    }
    if (operator == TONEMAP_ACES) {
        return min(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 1.0);
    }
    return min(x, 1.0);
}

// The sRGB curve of c in [0, 1]: 12.92 c below 0.0031308, else 1.055 c^(1/2.4) - 0.055.
vec3 srgb_encode(vec3 c) {
    vec3 low = 12.92 * c;
    vec3 high = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return vec3(c.r <= 0.0031308 ? low.r : high.r, c.g <= 0.0031308 ? low.g : high.g,
                c.b <= 0.0031308 ? low.b : high.b);
}
