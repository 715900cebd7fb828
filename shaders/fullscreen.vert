#version 330 core
// One triangle that covers the viewport, drawn as 3 vertices with no vertex buffer
// (viewer/renderer/gl_helpers.py): uv = (0,0) (2,0) (0,2), so uv runs over [0, 1] across the
// viewport, at NDC depth FULLSCREEN_DEPTH (deferred shading draws it at 1, the far plane).

#ifndef FULLSCREEN_DEPTH
#define FULLSCREEN_DEPTH 0.0
#endif

out vec2 uv;

void main() {
    uv = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(uv * 2.0 - 1.0, FULLSCREEN_DEPTH, 1.0);
}
