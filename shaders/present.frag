#version 330 core
// The viewer's present pass (viewer/app/gpu.py): the float view on the window, through the
// same display transform as PNGs (tonemap.glsl, the twin of viewer/tonemap.py).

#include "tonemap.glsl"

uniform sampler2D image;        // row 0 = top of the picture
uniform int mode;               // 0: linear radiance -> tone map -> sRGB; 1: 8-bit sRGB colours (heat map)
uniform float exposure_stops;
uniform int tonemap_operator;   // TONEMAP_CLAMP | TONEMAP_REINHARD | TONEMAP_ACES
in vec2 uv;
out vec4 color;

void main() {
    vec4 texel = texture(image, vec2(uv.x, 1.0 - uv.y));
    color = vec4(mode == 0 ? srgb_encode(tone_map(texel.rgb, exposure_stops, tonemap_operator)) : texel.rgb, 1.0);
}
