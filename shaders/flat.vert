#version 330 core
// Constant-colour program: mesh.vert's transform and nothing else. viewer/bench/speed.py draws the
// same geometry with it to measure the floor (vertex work, rasterising, depth, readback)
// under the lighting's cost. The includes give it the same Frame and Object blocks.

#include "lighting.glsl"
#include "frame.glsl"

in vec3 in_position;

void main() {
    gl_Position = model_view_projection * vec4(in_position, 1.0);
}
