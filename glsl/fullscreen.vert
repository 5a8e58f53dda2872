#version 450
// One triangle over the whole viewport from gl_VertexIndex (0, 1, 2): a resolve pass's
// proxy geometry, one fragment per pixel.
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
