#version 450
// The volume's bounding box as proxy geometry: 12 triangles generated from gl_VertexIndex,
// wound counter-clockwise seen from outside. The pipeline culls front faces, so every pixel
// the box covers gets one fragment, also with the camera inside the box. Projection follows
// src/scene/camera.rs; depth is not used.
#include "lib/params.glsl"
#include "lib/project.glsl"

const int FACES[36] = int[36](
    0, 4, 6,  0, 6, 2,   // -x
    1, 3, 7,  1, 7, 5,   // +x
    0, 1, 5,  0, 5, 4,   // -y
    2, 6, 7,  2, 7, 3,   // +y
    0, 2, 3,  0, 3, 1,   // -z
    4, 5, 7,  4, 7, 6    // +z
);

#if WORLD_OUT
// IOM's ray set-up passes rasterise the box's world positions (thesis Fig 3.32).
layout(location = 0) out vec3 v_world;
#endif

void main() {
#if CAMERA_TEMPLATE
    // Forward mapping's template (lib/ray.glsl) casts a ray from every pixel: one triangle
    // over the viewport, wound to survive the front-face culling; the rest degenerate.
    vec2 corner2 = vec2(gl_VertexIndex == 1 ? 3.0 : -1.0, gl_VertexIndex == 2 ? 3.0 : -1.0);
    gl_Position = gl_VertexIndex < 3 ? vec4(corner2, 0.0, 1.0) : vec4(0.0, 0.0, 0.0, 1.0);
#else
    int c = FACES[gl_VertexIndex];
    vec3 corner = vec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    vec3 p = mix(P.box_min, P.box_max, corner);
#if WORLD_OUT
    v_world = p;
#endif
    gl_Position = project(p);
#endif
}
