#version 330 core
// Constant-colour program (see flat.vert): every covered pixel gets the object's k_d, alpha 1.

#include "lighting.glsl"
#include "frame.glsl"

out vec4 frag_color;

void main() {
    frag_color = vec4(kd.rgb, 1.0);
}
