// Tangent frames from the gradient normal (thesis Sect. 5.2, Eq 5.12-5.15), twin of
// src/reference/tangent.rs: theta = atan(Nx, -Nz), phi = acos(clamp(Ny)) (Eq 5.13 with atan2
// and a clamped acos), B = (-cos phi sin theta, sin phi, cos phi cos theta) (Eq 5.14),
// T = B x N so that N = T x B (Eq 5.12). Defined at the poles; a zero gradient takes the
// frame of +y. mat3(T, B, N) takes tangent space to object space (Eq 5.15's T, inverted by
// its transpose).
#ifndef TANGENT_GLSL
#define TANGENT_GLSL
mat3 tangent_frame(vec3 n) {
    float len = length(n);
    n = len > 1e-12 ? n / len : vec3(0.0, 1.0, 0.0);
    float theta = atan(n.x, -n.z);
    float phi = acos(clamp(n.y, -1.0, 1.0));
    vec3 b = vec3(-cos(phi) * sin(theta), sin(phi), cos(phi) * cos(theta));
    b = normalize(b - n * dot(b, n));
    return mat3(cross(b, n), b, n);
}
#endif
