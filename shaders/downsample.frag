#version 330 core
// Supersampling (viewer/bench/gpu.py), a box filter: the mean of the factor x factor texels
// of the supersampled frame under this pixel.

uniform sampler2D supersampled;
uniform int factor;

out vec4 color;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * factor;
    vec4 sum = vec4(0.0);
    for (int b = 0; b < factor; ++b) {
        for (int a = 0; a < factor; ++a) {
            sum += texelFetch(supersampled, base + ivec2(a, b), 0);
        }
    }
    color = sum / float(factor * factor);
}
