// Tangent frames from the gradient normal (thesis Sect. 5.2, Eq 5.12-5.15), twin of
// src/reference/tangent.rs: theta = atan(Nx, -Nz), phi = acos(clamp(Ny)) (Eq 5.13 with atan2
// and a clamped acos), B = (-cos phi sin theta, sin phi, cos phi cos theta) (Eq 5.14),
// T = B x N so that N = T x B (Eq 5.12). Defined at the poles; a zero gradient takes the
// frame of +y. mat3(T, B, N) takes tangent space to object space (Eq 5.15's T, inverted by
// its transpose).
#ifndef TANGENT_GLSL
#define TANGENT_GLSL
#include "lib/intermediate.glsl"
mat3 tangent_frame(vec3 n) {
    float len = length(n);
    n = len > 1e-12 ? n / len : vec3(0.0, 1.0, 0.0);
    float theta = atan(n.x, -n.z);
    float phi = acos(clamp(n.y, -1.0, 1.0));
    vec3 b = vec3(-cos(phi) * sin(theta), sin(phi), cos(phi) * cos(theta));
    b = normalize(b - n * dot(b, n));
    return mat3(cross(b, n), b, n);
}

// Eq 5.14's frame about the pole `axis` (0: x, 1: y, 2: z) of a 2D mapping's intermediate
// surface (lib/intermediate.glsl's (around, along, across) order, a rotation): the frame of
// n seen with that axis as +y, rotated back. For an outward normal T points toward +u and B
// toward -v of the sphere or cylinder mapping about the same axis (twin:
// tangent_frame_axis in src/scene/effects/tangent.rs).
mat3 tangent_frame_axis(vec3 n, int axis) {
    mat3 f = tangent_frame(intermediate_to(n, axis));
    return mat3(intermediate_from(f[0], axis), intermediate_from(f[1], axis), intermediate_from(f[2], axis));
}
#endif
