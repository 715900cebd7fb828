#version 330 core
// The viewer's overlay lines (light markers, the picked point's vectors, the split divider):
// world-space segment ends with a colour each, drawn by viewer/app/gpu.py's LineOverlay.
uniform mat4 mvp;
in vec3 in_position;
in vec4 in_color;
out vec4 v_color;
void main() {
    v_color = in_color;
    gl_Position = mvp * vec4(in_position, 1.0);
}
