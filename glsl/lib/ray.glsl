// Camera rays and bounding-box entry/exit, the twins of Frame::ray and intersect_box in
// src/scene/camera.rs.

// Ray through the pixel centre at gl_FragCoord.xy (which already carries the +0.5).
// Perspective or orthographic is selected arithmetically (mix with 0 or 1 is exact), not
// by a branch on the uniform: lavapipe (Mesa 22.3) recompiled a fragment shader with such a
// branch at every submission and kept every copy, 0.75 MB a frame (issue 19).
#if CAMERA_TEMPLATE
#include "lib/intermediate.glsl"
// Forward mapping (thesis Sect. 5.1.1, Eq 5.1-5.3): the pixel is the texel (u, v), S(u, v) its
// point on the intermediate sphere (Eq 5.7; CAMERA_TEMPLATE 1) or cylinder (Eq 5.10; 2) of
// radius P.sx about P.eye with pole or axis TEMPLATE_AXIS, the ray its inward normal, so the
// first hit maps back to (u, v) by lib/intermediate.glsl. Twin: Template::ray in
// src/scene/template.rs.
void camera_ray(vec2 frag, vec2 viewport, out vec3 origin, out vec3 dir) {
    const float PI_ = 3.14159265358979;
    vec2 uv = frag / viewport;
    float theta = 2.0 * PI_ * (uv.x - 0.5);
#if CAMERA_TEMPLATE == 1
    float phi = PI_ * uv.y;
    vec3 r = vec3(sin(phi) * sin(theta), cos(phi), sin(phi) * cos(theta));
    float along = 0.0;
#else
    vec3 r = vec3(sin(theta), 0.0, cos(theta));
    float along = 0.5 - uv.y;
#endif
    // (around, along, across) back to x, y, z.
    vec3 a = intermediate_from(vec3(0.0, along, 0.0), TEMPLATE_AXIS);
    r = intermediate_from(r, TEMPLATE_AXIS);
    origin = P.eye + a + r * P.sx;
    dir = -r;
}

// A template ray ends at the centre (or the axis): beyond it lies the opposite texel's side.
float camera_ray_end() {
    return P.sx;
}
#else
void camera_ray(vec2 frag, vec2 viewport, out vec3 origin, out vec3 dir) {
    vec2 ndc = vec2(frag.x / viewport.x * 2.0 - 1.0, 1.0 - frag.y / viewport.y * 2.0);
    float persp = step(0.5, P.perspective);
    vec3 offset = P.right * (ndc.x * P.sx) + P.up * (ndc.y * P.sy);
    origin = P.eye + offset * (1.0 - persp);
    dir = mix(P.forward, normalize(P.forward + offset), persp);
}

float camera_ray_end() {
    return 3.0e38;
}
#endif

// Slab test. Returns (t_near, t_far); a miss has t_near >= t_far. An axis the ray runs
// parallel to never divides: it misses when the origin is outside that slab.
vec2 intersect_box(vec3 o, vec3 d, vec3 bmin, vec3 bmax) {
    float t0 = -3.0e38;
    float t1 = 3.0e38;
    for (int a = 0; a < 3; ++a) {
        if (abs(d[a]) < 1e-12) {
            if (o[a] < bmin[a] || o[a] > bmax[a]) return vec2(1.0, 0.0);
            continue;
        }
        float inv = 1.0 / d[a];
        float ta = (bmin[a] - o[a]) * inv;
        float tb = (bmax[a] - o[a]) * inv;
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    return vec2(t0, t1);
}

// Jittering (accel.jitter, thesis Sect. 3.3.3's sampling artefacts): the fraction of a step,
// in [0, 1), by which pixel (x, y) starts its ray, from a PCG hash of the pixel (24 bits, so
// float32 holds it exactly). Twin: pixel_jitter in src/scene/camera.rs.
float pixel_jitter(uvec2 px) {
    uint state = (px.x + 65536u * px.y) * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return float(((word >> 22u) ^ word) >> 8u) / 16777216.0;
}
