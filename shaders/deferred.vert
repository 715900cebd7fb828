#version 330 core
// Deferred shading, lighting pass: one triangle that covers the viewport (no vertex buffer),
// at depth 1 (the far plane), so a depth test "greater" keeps exactly the covered pixels.

void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));  // (0,0) (2,0) (0,2)
    gl_Position = vec4(corner * 2.0 - 1.0, 1.0, 1.0);
}
